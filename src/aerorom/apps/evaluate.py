"""aerorom-evaluate: test-split accuracy and prediction speed of a trained PI-ROM, with tables and plots.

Reads models/<model.name>/ and the dataset's test split; writes <paths.metrics_dir>/evaluate/<model.name>.json
(MAE, range-normalised MAPE, R2, max |error| of CL and CD; drag positivity and CL continuity on a dense grid;
NeuralFoil xlarge and xxxlarge on the same points; speed against XFOIL and NeuralFoil) and, under
<paths.reports_dir>/figures/rom/<model.name>/, the breakdown tables (per airfoil, per Re, targets, ROM vs NeuralFoil
per camber and per Re: compare_per_camber.csv, compare_per_re.csv) as CSV and the plots (parity, polars, error
heatmaps, lift surface, prediction time). A folder holding a seed ensemble (model=wing) is loaded as one.

Main overrides: model=iteration2|tuned|wing|...  evaluate.neuralfoil=false  evaluate.n_batch=10000
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import hydra_app
from aerorom.config import validate
from aerorom.rom.config import ModelConfig


def run(cfg: DictConfig) -> dict:
    from aerorom.data.tables import read_table
    from aerorom.io import save_figure, write_csv
    from aerorom.rom import evaluation, neuralfoil, plots, speed
    from aerorom.rom.ensemble import load_model
    from aerorom.workflow.metrics_files import write_metrics
    from aerorom.workflow.report.tables import target_table
    from aerorom.workflow.tracking.runs import tracked_run

    checked = validate(cfg, {"model": ModelConfig, "evaluate": evaluation.EvaluateConfig})
    name, opts = checked["model"].name, checked["evaluate"]
    rom = load_model(Path(cfg.paths.models_dir) / name)
    test_df = read_table(Path(cfg.paths.processed_dir) / str(cfg.dataset.name), "test")
    out = Path(cfg.paths.reports_dir) / "figures" / "rom" / name
    with tracked_run(cfg, stage="evaluate") as tracker:
        table = evaluation.predictions(rom, test_df)
        metrics = evaluation.evaluate(rom, test_df)
        metrics.update(evaluation.drag_positivity(rom))
        metrics.update(evaluation.lift_continuity(rom))
        use_nf = opts.neuralfoil and neuralfoil.neuralfoil_available()
        tables = {
            "predictions": table,
            "per_airfoil": evaluation.breakdown(table, "airfoil"),
            "per_re": evaluation.breakdown(table, "re"),
        }
        compared = {"rom": table}
        if use_nf:
            for size in neuralfoil.COMPARED_SIZES:
                nf_table = neuralfoil.neuralfoil_predictions(test_df, size)
                metrics.update(evaluation.table_metrics(nf_table, f"neuralfoil_{size}_test"))
                compared[f"neuralfoil_{size}"] = nf_table
                if size == "xlarge":  # the historical keys (report tables, targets) are xlarge's
                    metrics.update(evaluation.table_metrics(nf_table, "neuralfoil_test"))
                    tables["neuralfoil_per_airfoil"] = evaluation.breakdown(nf_table, "airfoil")
        for by in ("camber", "re"):
            if by in test_df:
                tables[f"compare_per_{by}"] = evaluation.compare_table(compared, by)
        sizes = {k: getattr(opts, k) for k in ("n_single", "n_batch", "repeats", "xfoil_repeats")}
        timing = speed.speed_benchmark(rom, **sizes, neuralfoil=use_nf)
        metrics.update(timing)
        tables["targets"] = target_table(metrics)
        paths = [write_csv(out / f"{key}.csv", frame) for key, frame in tables.items()]
        test_re = float(test_df["re"].max())
        figures = {
            "parity": plots.plot_parity(table, f"{name}: test split"),
            "polars": plots.plot_polars(table, f"{name} (lines) vs XFOIL (points), test split"),
            "error_heatmaps": plots.plot_error_heatmaps(table, f"{name}: |error| on the test split"),
            "lift_surface": plots.plot_lift_surface(rom, test_re),
            "prediction_time": plots.plot_speed(timing),
        }
        # the figures lay themselves out (constrained layout): no "tight" bounding box, which renders each twice
        paths += [save_figure(out / f"{key}.png", fig, bbox_inches=None) for key, fig in figures.items()]
        write_metrics(Path(cfg.paths.metrics_dir) / "evaluate" / f"{name}.json", metrics)
        tracker.log_metrics(metrics)
        for path in paths:
            tracker.log_artifact(path, "evaluation")
    print(tables["targets"].to_string(index=False))
    print(tables["per_airfoil"].to_string(index=False))
    return metrics


main = hydra_app(run)

if __name__ == "__main__":
    main()

"""aerorom-evaluate: test-split accuracy and prediction speed of a trained PI-ROM, with tables and plots.

Reads models/<model.name>/ and the dataset's test split; writes <paths.metrics_dir>/evaluate/<model.name>.json
(MAE, range-normalised MAPE, R2, max |error| of CL and CD; drag positivity and CL continuity on a dense grid;
NeuralFoil xlarge and xxxlarge on the same points; speed against XFOIL and NeuralFoil) and, under
<paths.reports_dir>/figures/rom/<model.name>/, the breakdown tables (per airfoil, per Re, targets, ROM vs NeuralFoil
per camber and per Re: compare_per_camber.csv, compare_per_re.csv) as CSV and the plots (parity, polars, error
heatmaps, lift surface, prediction time). A folder holding a seed ensemble (model=wing) is loaded as one.

A flapped section's model (model=s1223 dataset=section) is also scored per angle band (attached -5..10 deg, above
and inside the separated band, ``<who>_test_<band>_*``), beside its physics baseline alone (``physics_test_*``) and
NeuralFoil on the same flapped geometry; ``accuracy_bands.csv`` is that table.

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
    from aerorom.rom import evaluation
    from aerorom.rom.ensemble import load_model

    checked = validate(cfg, {"model": ModelConfig, "evaluate": evaluation.EvaluateConfig})
    name, opts = checked["model"].name, checked["evaluate"]
    # the inputs first: a missing model or table, or one of another kind, is reported before MLflow and matplotlib load
    rom = load_model(Path(cfg.paths.models_dir) / name)
    test_df = read_table(Path(cfg.paths.processed_dir) / str(cfg.dataset.name), "test")
    evaluation.table_queries(rom, test_df)
    from aerorom.io import save_figure, write_csv
    from aerorom.rom import neuralfoil, plots, speed
    from aerorom.workflow.metrics_files import write_metrics
    from aerorom.workflow.report.tables import section_targets, target_table
    from aerorom.workflow.tracking.runs import tracked_run

    section = cfg.dataset.get("coordinate_section")  # a flapped section's dataset: its hinge and separated band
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
        if section is not None:
            compared["physics"] = evaluation.physics_predictions(rom, test_df)
            metrics.update(evaluation.table_metrics(compared["physics"], "physics_test"))
        hinge = {} if section is None else {"hinge_x": float(section.hinge_x)}
        if use_nf:
            for size in neuralfoil.COMPARED_SIZES:
                nf_table = neuralfoil.neuralfoil_predictions(test_df, size, **hinge)
                metrics.update(evaluation.table_metrics(nf_table, f"neuralfoil_{size}_test"))
                compared[f"neuralfoil_{size}"] = nf_table
                if size == "xlarge":  # the historical keys (report tables, targets) are xlarge's
                    metrics.update(evaluation.table_metrics(nf_table, "neuralfoil_test"))
                    tables["neuralfoil_per_airfoil"] = evaluation.breakdown(nf_table, "airfoil")
        if section is not None:
            separated = float(section.separated_below_deg)
            for who, frame in compared.items():
                metrics.update(evaluation.band_metrics(frame, "test" if who == "rom" else f"{who}_test", separated))
            tables["accuracy_bands"] = evaluation.band_table(compared, separated)
        for by in ("camber", "re") if section is None else ("flap_deg", "re"):
            if by in test_df:
                tables[f"compare_per_{by}"] = evaluation.compare_table(compared, by)
        sizes = {k: getattr(opts, k) for k in ("n_single", "n_batch", "repeats", "xfoil_repeats")}
        timing = speed.speed_benchmark(rom, **sizes, neuralfoil=use_nf)
        metrics.update(timing)
        tables["targets"] = target_table(metrics, None if section is None else section_targets(metrics))
        paths = [write_csv(out / f"{key}.csv", frame) for key, frame in tables.items()]
        test_re = float(test_df["re"].max())
        figures = {
            "parity": plots.plot_parity(table, f"{name}: test split"),
            "polars": plots.plot_polars(table, f"{name} (lines) vs XFOIL (points), test split"),
            "error_heatmaps": plots.plot_error_heatmaps(table, f"{name}: |error| on the test split"),
            "lift_surface": plots.plot_lift_surface(rom, test_re),
            "prediction_time": plots.plot_speed(timing, speed.case_label(speed.speed_case(rom))),
        }
        # the figures lay themselves out (constrained layout): no "tight" bounding box, which renders each twice
        paths += [save_figure(out / f"{key}.png", fig, bbox_inches=None) for key, fig in figures.items()]
        write_metrics(Path(cfg.paths.metrics_dir) / "evaluate" / f"{name}.json", metrics)
        tracker.log_metrics(metrics)
        for path in paths:
            tracker.log_artifact(path, "evaluation")
    print(tables["targets"].to_string(index=False))
    print(tables["accuracy_bands" if section is not None else "per_airfoil"].to_string(index=False))
    return metrics


main = hydra_app(run)

if __name__ == "__main__":
    main()

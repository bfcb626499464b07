"""``aerorom-evaluate``: test-split accuracy and speed of ``models/<model.name>/``, with tables and plots.

Writes ``<paths.metrics_dir>/evaluate/<model.name>.json`` and, under ``<paths.reports_dir>/figures/rom/<model.name>/``,
the breakdown tables (per airfoil, per Re, targets) as CSV and the plots (parity, polars, error heatmaps, lift
surface, prediction-time bars).
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from aerorom import evaluation as ev
from aerorom.apps import conf_dir
from aerorom.config import validate
from aerorom.io import save_figure, write_csv, write_json
from aerorom.rom import PIROM
from aerorom.rom.train import ModelConfig, load_split
from aerorom.tracking import tracked_run


@hydra.main(version_base="1.3", config_path=conf_dir(), config_name="config")
def main(cfg: DictConfig) -> dict:
    checked = validate(cfg, {"model": ModelConfig, "evaluate": ev.EvaluateConfig})
    name, opts = checked["model"].name, checked["evaluate"]
    rom = PIROM.load(Path(cfg.paths.models_dir) / name)
    test_df = load_split(Path(cfg.paths.processed_dir) / str(cfg.dataset.name), "test")
    out = Path(cfg.paths.reports_dir) / "figures" / "rom" / name
    with tracked_run(cfg, stage="evaluate") as run:
        table = ev.predictions(rom, test_df)
        metrics = ev.evaluate(rom, test_df)
        metrics.update(ev.drag_positivity(rom))
        use_nf = opts.neuralfoil and ev.neuralfoil_available()
        tables = {"predictions": table, "per_airfoil": ev.breakdown(table, "airfoil"),
                  "per_re": ev.breakdown(table, "re")}
        if use_nf:
            nf_table = ev.neuralfoil_predictions(test_df)
            metrics.update(ev.table_metrics(nf_table, "neuralfoil_test"))
            tables["neuralfoil_per_airfoil"] = ev.breakdown(nf_table, "airfoil")
        speed = ev.speed_benchmark(rom, n_single=opts.n_single, n_batch=opts.n_batch, repeats=opts.repeats,
                                   xfoil_repeats=opts.xfoil_repeats, neuralfoil=use_nf)
        metrics.update(speed)
        tables["targets"] = ev.target_table(metrics)
        paths = [write_csv(out / f"{key}.csv", frame) for key, frame in tables.items()]
        te_re = float(test_df["re"].max())
        figures = {"parity": ev.plot_parity(table, f"{name}: test split"),
                   "polars": ev.plot_polars(table, f"{name} (lines) vs XFOIL (points), test split"),
                   "error_heatmaps": ev.plot_error_heatmaps(table, f"{name}: |error| on the test split"),
                   "lift_surface": ev.plot_lift_surface(rom, te_re),
                   "prediction_time": ev.plot_speed(speed)}
        paths += [save_figure(out / f"{key}.png", fig) for key, fig in figures.items()]
        write_json(Path(cfg.paths.metrics_dir) / "evaluate" / f"{name}.json", metrics)
        run.log_metrics(metrics)
        for path in paths:
            run.log_artifact(path, "evaluation")
    print(tables["targets"].to_string(index=False))
    print(tables["per_airfoil"].to_string(index=False))
    return metrics


if __name__ == "__main__":
    main()

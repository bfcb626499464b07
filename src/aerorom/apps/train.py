"""``aerorom-train``: fit ``cfg.model`` on ``cfg.dataset`` (train + val splits) and save ``models/<model.name>/``.

Writes ``<paths.metrics_dir>/train/<model.name>.json`` (train/val metrics), the training history next to the
model, a loss-curve plot under ``<paths.reports_dir>/figures/rom/<model.name>/``, and returns the validation
objective (val CL + CD range-normalised MAPE, %), which Hydra's Optuna sweeper minimises.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from aerorom.apps import conf_dir
from aerorom.config import validate
from aerorom.evaluation import plot_training_history
from aerorom.io import save_figure, write_csv, write_json
from aerorom.rom.train import ModelConfig, fit_pirom, load_split
from aerorom.tracking import log_pirom_model, tracked_run


@hydra.main(version_base="1.3", config_path=conf_dir(), config_name="config")
def main(cfg: DictConfig) -> float:
    model_cfg = validate(cfg, {"model": ModelConfig})["model"]
    data_dir = Path(cfg.paths.processed_dir) / str(cfg.dataset.name)
    train_df, val_df = load_split(data_dir, "train"), load_split(data_dir, "val")
    model_dir = Path(cfg.paths.models_dir) / model_cfg.name
    figures = Path(cfg.paths.reports_dir) / "figures" / "rom" / model_cfg.name
    with tracked_run(cfg, stage="train") as run:
        rom, history = fit_pirom(train_df, val_df, model_cfg, seed=int(cfg.seed))
        rom.save(model_dir)
        write_csv(model_dir / "history.csv", history)
        metrics = dict(rom.metrics)
        write_json(Path(cfg.paths.metrics_dir) / "train" / f"{model_cfg.name}.json", metrics)
        loss_plot = save_figure(figures / "training_history.png",
                                plot_training_history(history, f"training: {model_cfg.name}"))
        run.log_metrics(metrics)
        run.log_artifact(loss_plot, "figures")
        log_pirom_model(run, model_dir, score=metrics["val_objective"])
    print(", ".join(f"{k}={v:.6g}" for k, v in sorted(metrics.items()) if k.startswith(("val_", "best_"))))
    return float(metrics["val_objective"])


if __name__ == "__main__":
    main()

"""aerorom-train: fit a PI-ROM variant (conf/model/<name>.yaml) on a dataset's train split, selected on val.

Saves models/<model.name>/ (weights, meta.json, history.csv), <paths.metrics_dir>/train/<model.name>.json
(train/val metrics), a loss-curve plot under <paths.reports_dir>/figures/rom/<model.name>/, logs the model to
MLflow and registers it. Returns the validation objective (val CL + CD range-normalised MAPE, %), which
hparams_search=rom_optuna minimises. The test split is never read.

With model.ensemble_size > 1 (model=wing) the folder is a seed ensemble (members + manifest, rom.ensemble).

Main overrides: model=iteration1|iteration2|tuned|physics|wing  model.width=48  model.epochs=2000  seed=1
                model=s1223 dataset=section (the flapped section: flap deflection in place of camber)
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import hydra_app
from aerorom.config import validate
from aerorom.rom.config import ModelConfig


def run(cfg: DictConfig) -> float:
    model_cfg = validate(cfg, {"model": ModelConfig})["model"]
    from aerorom.data.tables import read_table

    data_dir = Path(cfg.paths.processed_dir) / str(cfg.dataset.name)
    # the tables first: a missing or malformed one is reported before torch and MLflow load (~4 s)
    train_df, val_df = read_table(data_dir, "train"), read_table(data_dir, "val")
    from aerorom.io import save_figure, write_csv, write_json
    from aerorom.rom.plots import plot_training_history
    from aerorom.rom.train import fit_ensemble, fit_pirom
    from aerorom.workflow.tracking.registry import log_pirom_model
    from aerorom.workflow.tracking.runs import tracked_run

    model_dir = Path(cfg.paths.models_dir) / model_cfg.name
    figures = Path(cfg.paths.reports_dir) / "figures" / "rom" / model_cfg.name
    with tracked_run(cfg, stage="train") as tracker:
        fit = fit_ensemble if model_cfg.ensemble_size > 1 else fit_pirom
        section = cfg.dataset.get("coordinate_section")  # a flapped section's: its flap hinge for the baseline
        hinge_x = None if section is None else float(section.hinge_x)
        rom, history = fit(train_df, val_df, model_cfg, seed=int(cfg.seed), hinge_x=hinge_x)
        rom.save(model_dir)
        write_csv(model_dir / "history.csv", history)
        write_csv(figures / "history.csv", history)  # the loss curves as data: a DVC plot
        metrics = dict(rom.metrics)
        write_json(Path(cfg.paths.metrics_dir) / "train" / f"{model_cfg.name}.json", metrics)
        loss_plot = save_figure(
            figures / "training_history.png", plot_training_history(history, f"training: {model_cfg.name}")
        )
        tracker.log_dataset(train_df, f"{cfg.dataset.name}/train", data_dir / "train.csv", "training")
        tracker.log_dataset(val_df, f"{cfg.dataset.name}/val", data_dir / "val.csv", "validation")
        tracker.log_metrics(metrics)
        tracker.log_artifact(loss_plot, "figures")
        log_pirom_model(tracker, model_dir, score=metrics["val_objective"])
    print(", ".join(f"{k}={v:.6g}" for k, v in sorted(metrics.items()) if k.startswith(("val_", "best_"))))
    return float(metrics["val_objective"])


main = hydra_app(run)

if __name__ == "__main__":
    main()

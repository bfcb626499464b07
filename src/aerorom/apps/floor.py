"""aerorom-floor: a trained ROM's test error beside interpolating the neighbouring XFOIL polars (what the data allow).

Reads models/<model.name>/ and the dataset's splits; every test polar held out along one axis (camber or Re) is
also predicted from the train + val polars beside it (linear and cubic in camber or ln Re). Writes
<paths.metrics_dir>/floor/<model.name>.json: the mean absolute CL and CD errors of the ROM and both interpolants
per angle-of-attack band, and the estimate of XFOIL's own polar-to-polar scatter (see aerorom.rom.floor).

Main overrides: model=wing dataset=wing (the pipeline's floor stage)
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import hydra_app
from aerorom.config import validate
from aerorom.rom.config import ModelConfig


def run(cfg: DictConfig) -> dict:
    import pandas as pd

    from aerorom.data.tables import read_table
    from aerorom.io import write_json
    from aerorom.rom.ensemble import load_model
    from aerorom.rom.floor import data_floor, floor_frame
    from aerorom.workflow.tracking.runs import tracked_run

    name = validate(cfg, {"model": ModelConfig})["model"].name
    data = Path(cfg.paths.processed_dir) / str(cfg.dataset.name)
    # inputs first: a missing model or split fails before the MLflow store is touched
    rom = load_model(Path(cfg.paths.models_dir) / name)
    test = read_table(data, "test")
    seen = pd.concat([read_table(data, "train"), read_table(data, "val")], ignore_index=True)
    with tracked_run(cfg, stage="floor") as tracker:
        result = {"model": name, "dataset": str(cfg.dataset.name), **data_floor(rom, test, seen)}
        path = write_json(Path(cfg.paths.metrics_dir) / "floor" / f"{name}.json", result)
        tracker.log_metrics({k: v for k, v in result.items() if k.startswith("scatter_floor")})
        tracker.log_artifact(path, "floor")
    with pd.option_context("display.width", 160, "display.max_columns", 10, "display.float_format", "{:.3g}".format):
        print(
            f"test points {len(test)}; on one-axis held-out polars {result['points_one_axis']}; with all four "
            f"neighbours {result['points']}; polars held out along both axes (left out): "
            f"{result['polars_held_out_both_axes']}"
        )
        print(floor_frame(result))
    print(
        f"scatter floor estimate (upper bound where curvature remains): CL {result['scatter_floor_cl_mae']:.4f}, "
        f"CD {result['scatter_floor_cd_mae']:.6f}"
    )
    print(f"wrote {path}")
    return result


main = hydra_app(run)

if __name__ == "__main__":
    main()

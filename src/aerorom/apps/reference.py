"""aerorom-reference: the F1 car against TUM's open-source laptime-simulation (lap times, cornering, DRS gain).

The car of conf/vehicle/f1.yaml with a fixed wing (no per-track tuning) on the racing lines of paths.tracks_dir,
loaded as track=circuit loads them, the plant the XFOIL table of aero.table_csv; TUM's figures are
<paths.tracks_dir>/reference_laptimes.csv. Writes <paths.reports_dir>/lap_reference/lap_reference.json (one row per
lap and circle, the summary against the targets) and lap_reference.png; see aerorom.simulation.reference.

Main overrides: paths.tracks_dir=/path/to/tracks  aero.table_csv=data/processed/wing/all.csv
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import compose, hydra_app, vehicle_from_conf
from aerorom.config import validate


def run(cfg: DictConfig) -> dict:
    import pandas as pd

    from aerorom.simulation import reference
    from aerorom.simulation.aero import AeroConfig, build_plant_aero
    from aerorom.simulation.track import TrackConfig
    from aerorom.workflow.tracking.runs import tracked_run

    tracks = Path(cfg.paths.tracks_dir)
    # inputs first: a missing table or reference file fails before the MLflow store is touched
    plant = build_plant_aero(validate(cfg, {"aero": AeroConfig})["aero"])
    ref = reference.read_reference(tracks / "reference_laptimes.csv")
    # TUM's car and the pipeline's circuits whatever this run's vehicle/track groups: the comparison is of that car
    car = vehicle_from_conf("f1", plant)
    circuit = validate(compose("track=circuit"), {"track": TrackConfig})["track"]
    with tracked_run(cfg, stage="reference") as tracker:
        table = reference.reference_table(car, plant, ref, tracks / "racelines", circuit.smoothing_m)
        summary = reference.summarise(table)
        files = reference.write_reference(Path(cfg.paths.reports_dir) / "lap_reference", table, summary)
        tracker.log_metrics({k: float(v) for k, v in summary.items()})
        for path in files:
            tracker.log_artifact(path, "lap_reference")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.round(3).to_string(index=False))
    print(reference.summary_line(summary))
    print(f"wrote {', '.join(str(p) for p in files)}")
    return summary


main = hydra_app(run)

if __name__ == "__main__":
    main()

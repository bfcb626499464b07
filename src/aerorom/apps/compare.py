"""aerorom-compare: every wing controller against the fixed wing and DRS, deciding with the ROM and with XFOIL.

Laps on the synthetic sprint (compare.sprint_vehicle) and on the real circuits in compare.circuits
(compare.circuit_vehicle, racing lines from paths.tracks_dir), each controller once with the PI-ROM of model.name
and once with the XFOIL table in the loop; rom_minus_table_s is what having the ROM instead of XFOIL costs.
Writes the table (CSV and Markdown) and bar plots to compare.out_dir and the headline figures to
compare.metrics_file.

With compare.laps (controller -> experiment) it drives nothing: the table is made from those experiments' laps on
compare.circuits as aerorom-simulate wrote them (paths.metrics_dir/simulate/<experiment>/<circuit>.json), e.g. the
S1223 wing's: '+compare.laps={fixed:s1223_fixed,drs:s1223_drs,predictive:s1223_predictive,oracle:s1223_oracle}'.
Any label names a controller's rows (the 2026 car's: fixed, drs, two_mode, partial, predictive, oracle); fixed and
oracle are needed. Laps that carry aero_balance_shift_max_pct (a two-wing car's) add that column and each
controller's largest shift to the headline figures.

compare.deciders=[xfoil_table] leaves the ROM out (no model is read); compare.driven=<an earlier table's CSV> takes
the laps it holds as they are and drives the rest (the pipeline: compare_table drives the laps that do not decide
with the ROM, compare only the ROM's).

Main overrides: model=iteration2  compare.method=qss|ode  compare.circuits=[Spielberg,Montreal]  +compare.laps={...}
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import hydra_app, vehicle_from_conf
from aerorom.config import validate

# the laps table's Markdown columns; aero_balance_shift_max_pct only where the laps carry it (a two-wing car's)
LAPS_SHOWN = [
    "track",
    "controller",
    "lap_time_s",
    "delta_vs_fixed_s",
    "energy_drag_kj",
    "drag_energy_vs_fixed_kj",
    "aero_balance_shift_max_pct",
    "gain_vs_fixed_pct_of_oracle",
]
SHOWN = [
    "track",
    "controller",
    "aero",
    "lap_time_s",
    "delta_vs_fixed_s",
    "delta_vs_drs_s",
    "energy_drag_kj",
    "drag_energy_vs_fixed_kj",
    "energy_wing_drag_kj",
    "rom_minus_table_s",
    "controller_step_p99_ms",
    "rom_out_of_envelope_frac",
]


def run(cfg: DictConfig) -> dict:
    import pandas as pd

    from aerorom.io import write_csv, write_text
    from aerorom.simulation import track as tracks
    from aerorom.simulation.aero import AeroConfig, AeroModel, RomAero, build_plant_aero
    from aerorom.simulation.compare import CompareConfig, compare_controllers, laps_table, read_driven, summary
    from aerorom.simulation.lap import SimConfig
    from aerorom.simulation.plots import plot_comparison
    from aerorom.workflow.metrics_files import write_metrics
    from aerorom.workflow.tracking.runs import tracked_run

    checked = validate(cfg, {"compare": CompareConfig, "aero": AeroConfig, "sim": SimConfig})
    opts, aero_cfg = checked["compare"], checked["aero"]
    if opts.laps:  # the laps are driven already: read them (a missing one fails before the MLflow run opens)
        table = laps_table(Path(cfg.paths.metrics_dir) / "simulate", opts.laps, opts.circuits)
        stem, shown = "laps", table[[c for c in LAPS_SHOWN if c in table]].round(3)
    else:
        sim = dataclasses.replace(checked["sim"], method=opts.method)
        driven = read_driven(opts.driven) if opts.driven else None
        plant = build_plant_aero(aero_cfg)
        rom_dir = Path(cfg.paths.models_dir) / str(cfg.model.name)  # read only if the ROM decides
        deciders: dict[str, AeroModel] = {d: RomAero.load(rom_dir) if d == "rom" else plant for d in opts.deciders}
        cases = [(tracks.sprint(), vehicle_from_conf(opts.sprint_vehicle, plant))]
        circuit_car = vehicle_from_conf(opts.circuit_vehicle, plant)
        folder = Path(cfg.paths.tracks_dir) / "racelines"
        cases += [(tracks.from_csv(folder / f"{name}.csv", name=name), circuit_car) for name in opts.circuits]
    with tracked_run(cfg, stage="compare") as tracker:
        if not opts.laps:
            table = compare_controllers(cases, plant, deciders, sim=sim, workers=opts.workers, driven=driven)
            stem, shown = f"compare_{opts.method}", table[SHOWN].round(3)
        out = Path(opts.out_dir)
        files = [
            write_csv(out / f"{stem}.csv", table),
            write_text(out / f"{stem}.md", shown.to_markdown(index=False) + "\n"),
        ]
        files += plot_comparison(table, out, suffix="_laps" if opts.laps else f"_{opts.method}")
        headline = summary(table)
        if opts.metrics_file:
            files += write_metrics(opts.metrics_file, headline)
        tracker.log_metrics(headline)
        for path in files:
            tracker.log_artifact(path, "compare")
    with pd.option_context("display.width", 250, "display.max_columns", 20, "display.max_rows", 200):
        print(shown.to_string(index=False))
    for key, value in headline.items():
        print(f"{key}: {value:.4f}")
    return headline


main = hydra_app(run)

if __name__ == "__main__":
    main()

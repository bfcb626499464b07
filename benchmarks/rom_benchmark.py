"""Accuracy and speed of the trained PI-ROM variants on the paper test split (Re 1e6), against the issue's targets,
the source paper and NeuralFoil. Prints tables; writes nothing.

    python benchmarks/rom_benchmark.py [--models-dir models] [--data data/processed/paper] [--variants physics,...]
        [--n-single 20000] [--n-batch 100000] [--repeats 7] [--xfoil-repeats 5]

Train the variants first (``aerorom-train model=<variant>``). XFOIL is timed once (real binary, NACA 2412, Re 1e6,
alpha 5 deg) and shared by all variants; each ROM's single-query latency is the best of ``--repeats`` timeit runs
(the median is printed too: on a shared machine it shows the noise).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from aerorom.data.tables import read_table
from aerorom.rom import PIROM, neuralfoil
from aerorom.rom import evaluation as ev
from aerorom.rom import speed as rom_speed
from aerorom.workflow.report.source_study import PAPER
from aerorom.workflow.report.tables import ROM_METRICS, target_table

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models-dir", type=Path, default=ROOT / "models")
    parser.add_argument("--data", type=Path, default=ROOT / "data" / "processed" / "paper")
    parser.add_argument("--variants", default="physics,iteration1,iteration2,tuned")
    parser.add_argument("--n-single", type=int, default=20000)
    parser.add_argument("--n-batch", type=int, default=100000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--xfoil-repeats", type=int, default=5)
    args = parser.parse_args()

    test = read_table(args.data, "test")
    rows = []
    xfoil_timing = None
    for name in args.variants.split(","):
        directory = args.models_dir / name
        if not (directory / "meta.json").is_file():
            print(f"skip {name}: no model in {directory}")
            continue
        rom = PIROM.load(directory)
        row = {"variant": name, **ev.evaluate(rom, test), **ev.drag_positivity(rom)}
        speed = rom_speed.speed_benchmark(
            rom,
            n_single=args.n_single,
            n_batch=args.n_batch,
            repeats=args.repeats,
            xfoil_repeats=args.xfoil_repeats if xfoil_timing is None else 1,
            neuralfoil=False,
        )
        if xfoil_timing is None:  # time XFOIL carefully once; every variant is compared with the same figures
            xfoil_timing = {k: speed[k] for k in ("xfoil_query_ms", "xfoil_sweep_point_ms")}
        speed.update(xfoil_timing)
        speed["speedup_vs_xfoil"] = speed["xfoil_query_ms"] * 1e3 / speed["rom_query_us"]
        speed["speedup_vs_xfoil_sweep"] = speed["xfoil_sweep_point_ms"] * 1e3 / speed["rom_query_us"]
        rows.append({**row, **speed})
    if neuralfoil.neuralfoil_available():
        nf = neuralfoil.neuralfoil_metrics(test, prefix="test")
        nf_speed = rom_speed.speed_benchmark(
            PIROM.load(args.models_dir / rows[0]["variant"]),
            n_single=200,
            n_batch=1000,
            repeats=3,
            xfoil_repeats=1,
            neuralfoil=True,
        )
        rows.append(
            {
                "variant": "NeuralFoil xlarge",
                **nf,
                "rom_query_us": nf_speed["neuralfoil_query_us"],
                "rom_batch_us_per_query": nf_speed["neuralfoil_batch_us_per_query"],
            }
        )
    rows.append({"variant": "paper (source study)", **PAPER})
    table = pd.DataFrame(rows).set_index("variant")
    accuracy = [*ROM_METRICS[:6], "test_cl_max_abs", "test_cd_max_abs"]
    speed_cols = [
        "rom_query_us",
        "rom_query_us_median",
        "rom_batch_us_per_query",
        "xfoil_query_ms",
        "xfoil_sweep_point_ms",
        "speedup_vs_xfoil",
        "speedup_vs_xfoil_sweep",
        "grid_cd_min",
        "grid_cd_nonpositive",
    ]
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.float_format", "{:.6g}".format):
        print("\nAccuracy on the test split (Re 1e6, outside the training Re range):")
        print(table.reindex(columns=accuracy).to_string())
        print("\nSpeed (µs per query unless noted) and drag positivity on a dense envelope grid:")
        print(table.reindex(columns=speed_cols).to_string())
        print("\nTargets:")
        for name in table.index:
            if name.startswith(("paper", "NeuralFoil")):
                continue
            met = target_table(table.loc[name].to_dict())
            print(
                f"  {name:12s} "
                + "  ".join(f"{r.metric}={r.value:.4g}({'ok' if r.met else 'MISS'})" for r in met.itertuples())
            )


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()

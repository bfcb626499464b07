"""How far training results move under last-bit differences (another CPU's kernels), per selection rule.

    python benchmarks/rom_repro.py [--model wing] [--seed 42] [--ulps 4] [--out metrics/seeds/wing_repro.json]

Trains the model twice from the same seed, the second time with every training target moved by a few ulps (a
stand-in for a CPU whose kernels round differently: the two runs start bit-identical and diverge only through
rounding). Reports, for both runs, the epoch each selection rule keeps (best / smoothed / fixed, from the same
validation curve) and the test and val metrics of the fixed-length state, and their differences.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from aerorom.data.tables import read_table
from aerorom.rom import evaluation as ev
from aerorom.rom.train import fit_pirom, select_check

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("test_cl_mae", "test_cd_mae", "test_cl_max_abs", "test_cd_max_abs", "val_cl_mae", "val_cd_mae")


def _model_config(name: str) -> dict:
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from aerorom.apps import conf_dir

    with initialize_config_dir(config_dir=conf_dir(), version_base=None):
        cfg = compose("config", overrides=[f"model={name}", "tracking=none"])
    out = OmegaConf.to_container(cfg.model, resolve=True)
    assert isinstance(out, dict)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="wing")
    parser.add_argument("--seed", type=int, default=42)
    parser.add_argument("--ulps", type=int, default=4)
    parser.add_argument("--data", type=Path, default=ROOT / "data" / "processed" / "wing")
    parser.add_argument("--out", type=Path, default=ROOT / "metrics" / "seeds" / "wing_repro.json")
    args = parser.parse_args()

    import torch

    torch.set_num_threads(1)
    cfg = {**_model_config(args.model), "ensemble_size": 1, "selection": "fixed"}
    train, val, test = (read_table(args.data, s) for s in ("train", "val", "test"))
    nudged = train.copy()
    for col in ("cl", "cd"):
        values = nudged[col].to_numpy(float)
        for _ in range(args.ulps):
            values = np.nextafter(values, np.inf)
        nudged[col] = values
    runs = {}
    for label, frame in (("reference", train), ("nudged", nudged)):
        rom, history = fit_pirom(frame, val, cfg, seed=args.seed, progress=False)
        metrics = ev.evaluate(rom, test)
        metrics.update(ev.evaluate(rom, val, prefix="val"))
        curve, epochs = history["val_loss"].to_numpy(), history["epoch"].to_numpy()
        runs[label] = {
            **{k: float(metrics[k]) for k in KEYS},
            "epoch_best": int(epochs[select_check(curve, "best")]),
            "epoch_smoothed": int(epochs[select_check(curve, "smoothed", cfg["selection_window"], 0.02)]),
            "epoch_fixed": int(epochs[-1]),
        }
        print(label, runs[label], flush=True)
    diff = {k: abs(runs["reference"][k] - runs["nudged"][k]) for k in runs["reference"]}
    rel = {k: diff[k] / abs(runs["reference"][k]) for k in KEYS if runs["reference"][k]}
    print("abs diff", diff)
    print("rel diff", rel)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"runs": runs, "abs_diff": diff, "rel_diff": rel}, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

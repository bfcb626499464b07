"""How far a trained model moves on another CPU, per model-selection rule (figures, not pass/fail).

    python benchmarks/rom_repro.py --model tuned [--seed 42] [--out metrics/seeds/tuned_repro.json]
        [--perturb kernels=default --perturb ulps=4 ...]

Trains the deployed configuration of ``--model`` (its dataset, selection rule and refit) once as this machine
does (the *reference*) and once per perturbation, each in its own process:

- ``kernels=<cap>``: PyTorch's vectorised CPU kernels of another instruction set (``ATEN_CPU_CAPABILITY``: ``default``
  is what a CPU without AVX2/AVX-512 runs; sums are ordered differently, so the last bits differ as on another
  machine).
- ``ulps=<n>``: every training target moved by ``n`` units in the last place (rounding noise in the data).

Both runs start bit-identical and diverge only through rounding, so their difference is what another x86-64 machine
can produce. Reported per run: the check each selection rule (best / smoothed / fixed) picks from the same
validation curve, and the deployed model's test and val metrics; then the largest difference to the reference.
The committed metrics are reproducible within these differences (README states the tolerance).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("test_cl_mae", "test_cd_mae", "test_cl_r2", "test_cd_r2", "val_objective", "refit_epochs")
RULES = ("best", "smoothed", "fixed")


def _model_and_dataset(name: str) -> tuple[dict, str]:
    import yaml

    from aerorom.apps import compose

    # the dataset the pipeline trains this variant on: dvc.yaml's `variants` (one source of truth)
    spec = yaml.safe_load((ROOT / "dvc.yaml").read_text())
    variants = next(v["variants"] for v in spec["vars"] if "variants" in v)
    if name not in variants:
        raise SystemExit(f"--model {name}: not a pipeline variant; choose from {sorted(variants)}")
    cfg = compose(f"model={name}", "tracking=none", f"dataset={variants[name]['dataset']}")
    from omegaconf import OmegaConf

    model = OmegaConf.to_container(cfg.model, resolve=True)
    assert isinstance(model, dict)
    return model, str(cfg.dataset.name)


def run_once(model: str, seed: int, ulps: int) -> dict:
    """Train and evaluate the deployed configuration in this process; the figures of one run."""
    import torch

    from aerorom.data.tables import read_table
    from aerorom.rom import evaluation as ev
    from aerorom.rom.config import as_model_config
    from aerorom.rom.train import fit_pirom, select_check

    torch.set_num_threads(1)  # the stage's own setting: thread count changes the sums as well
    cfg, dataset = _model_and_dataset(model)
    cfg = {**cfg, "ensemble_size": 1}
    data = ROOT / "data" / "processed" / dataset
    train, val, test = (read_table(data, s) for s in ("train", "val", "test"))
    for col in ("cl", "cd"):
        values = train[col].to_numpy(float)
        for _ in range(ulps):
            values = np.nextafter(values, np.inf)
        train[col] = values
    rom, history = fit_pirom(train, val, cfg, seed=seed, progress=False)
    metrics = {**rom.metrics, **ev.evaluate(rom, test)}
    curve, epochs = history["val_loss"].to_numpy(float), history["epoch"].to_numpy()  # the held-out fit's curve
    schema = as_model_config(cfg)  # the defaults of keys the variant's YAML leaves out, values parsed
    picks = {
        rule: int(epochs[select_check(curve, rule, schema.selection_window, schema.selection_tolerance)])
        for rule in RULES
    }
    return {
        "capability": torch.backends.cpu.get_cpu_capability(),
        "selection": schema.selection,
        "epoch_by_rule": picks,
        **{k: float(metrics[k]) for k in KEYS if k in metrics},
    }


def _in_subprocess(model: str, seed: int, perturbation: str) -> dict:
    kind, _, value = perturbation.partition("=")
    env = dict(os.environ)
    ulps = 0
    if kind == "kernels":
        env["ATEN_CPU_CAPABILITY"] = value
    elif kind == "ulps":
        ulps = int(value)
    elif kind != "none":
        raise SystemExit(f"--perturb {perturbation!r}: expected kernels=<capability>, ulps=<n> or none")
    args = [sys.executable, __file__, "--worker", "--model", model, "--seed", str(seed), "--ulps", str(ulps)]
    done = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    if done.returncode:
        raise SystemExit(f"run {perturbation} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="tuned")
    parser.add_argument("--seed", type=int, default=42)
    parser.add_argument("--perturb", action="append", help="kernels=<cap> | ulps=<n> (repeatable)")
    parser.add_argument("--out", type=Path)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--ulps", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(run_once(args.model, args.seed, args.ulps)))
        return
    from aerorom import io

    runs = {"reference": _in_subprocess(args.model, args.seed, "none")}
    for perturbation in args.perturb or ["kernels=default", "ulps=4"]:
        runs[perturbation] = _in_subprocess(args.model, args.seed, perturbation)
    ref = runs["reference"]
    rows = []
    for label, run in runs.items():
        picks = " ".join(f"{rule} {run['epoch_by_rule'][rule]:>5}" for rule in RULES)
        figures = " ".join(f"{k} {run[k]:.6g}" for k in KEYS if k in run)
        rows.append(f"{label:<16} {run['capability']:<8} {picks}  {figures}")
    spread = {
        k: max(abs(run[k] - ref[k]) for run in runs.values()) for k in KEYS if all(k in run for run in runs.values())
    }
    jumps = {
        rule: max(abs(r["epoch_by_rule"][rule] - ref["epoch_by_rule"][rule]) for r in runs.values()) for rule in RULES
    }
    print(f"model {args.model} (selection: {ref['selection']}), seed {args.seed}")
    print("\n".join(rows))
    print("largest epoch jump per rule:", jumps)
    print("largest difference of the deployed model's figures:", {k: f"{v:.3g}" for k, v in spread.items()})
    out = args.out or ROOT / "metrics" / "seeds" / f"{args.model}_repro.json"
    io.write_json(out, {"runs": runs, "epoch_jump_by_rule": jumps, "max_abs_diff": spread})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

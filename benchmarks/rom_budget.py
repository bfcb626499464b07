"""Accuracy of the wing model against its training time: the deployed seed ensemble (conf/model/wing.yaml) trained at
several budgets (members, Adam epochs, L-BFGS iterations, floating-point type), scored on the wing test split. Run by
hand (not a DVC stage; each budget trains the model once more):

    python benchmarks/rom_budget.py [--data data/processed/wing] [--out reports/rom_budget] [--budgets b1,b2]

Each budget is conf/model/wing.yaml with the schedule keys below replaced; ``deployed`` is the committed
configuration itself. Writes ``budget.csv`` (one row per budget: wall and CPU seconds of ``fit_ensemble``
in-process, without the app's start-up; the test CL / CD MAE and R^2) and ``budget.png`` (test MAE against training
time, with the issue-23 targets), and prints the table. Rows already in ``budget.csv`` for other budgets are kept;
``--before`` adds the model the pipeline deployed before this schedule (a five-seed ensemble distilled into one
network, 2961 s + 950 s) as a point from its committed test figures (``BEFORE``), not re-run: it took an hour.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
# the deployed model's test figures before this schedule (metrics/evaluate/wing.json of that reproduction), and the
# issue's bound: no worse than those by more than 5 %
BEFORE = {"test_cl_mae": 0.003572748547596505, "test_cd_mae": 0.0005120799090045891}
BEFORE.update(test_cl_r2=0.9995220564720236, test_cd_r2=0.9949618574522775)
BEFORE_SECONDS = 2961.0 + 950.0

# name -> the schedule keys replaced in conf/model/wing.yaml (deployed: 900 Adam epochs at batch 128, then 250 float32
# L-BFGS iterations); the rows measured before the float32 L-BFGS phase name their float64 one
F64 = {"lbfgs_dtype": "float64"}
BUDGETS: dict[str, dict] = {
    "b1": {"epochs": 150, "lbfgs_steps": 100, **F64},
    "b2": {"epochs": 300, "lbfgs_steps": 250, **F64},
    "b3": {"epochs": 600, "lbfgs_steps": 500, **F64},
    "e750": {"epochs": 750, "lbfgs_steps": 500, **F64},
    "e1200": {"epochs": 1200, "lbfgs_steps": 500, **F64},
    "lbfgs500_f64": {"lbfgs_steps": 500, **F64},
    "lbfgs250_f64": {**F64},
    "lbfgs500_f32": {"lbfgs_steps": 500},
    "deployed": {},
}


def model_config(overrides: dict) -> dict:
    """conf/model/wing.yaml merged over the configs it inherits from (Hydra defaults), then ``overrides``."""
    from omegaconf import OmegaConf

    def load(name: str) -> dict:
        raw = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "model" / f"{name}.yaml"))
        assert isinstance(raw, dict)
        merged: dict = {}
        for parent in (d for d in raw.pop("defaults", []) if d != "_self_"):
            merged.update(load(parent))
        return {**merged, **raw}

    return {**load("wing"), **overrides}


def _cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)  # the ensemble's worker processes
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def run_budget(name: str, data: Path, seed: int) -> dict:
    from aerorom.data.tables import read_table
    from aerorom.rom.evaluation import evaluate
    from aerorom.rom.train import fit_ensemble

    train, val, test = (read_table(data, s) for s in ("train", "val", "test"))
    row: dict = {"budget": name, **BUDGETS[name]}
    t0, c0 = time.perf_counter(), _cpu_seconds()
    ensemble, _ = fit_ensemble(train, val, model_config(BUDGETS[name]), seed=seed, progress=False)
    row.update(wall_s=time.perf_counter() - t0, cpu_s=_cpu_seconds() - c0)
    # what else ran: on 2 cores a busy machine inflates both times (not the accuracy)
    row.update(adam="fused", machine=f"load {os.getloadavg()[0]:.1f}")
    row["val_objective"] = ensemble.metrics["val_objective"]
    scores = evaluate(ensemble, test)
    row.update({k: scores[k] for k in BEFORE})
    return row


def plot(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    fig = Figure(figsize=(10, 4.2), layout="constrained")
    # CPU seconds: on 2 cores another job inflates a fit's wall time, not its CPU time; the model deployed before
    # has its stage wall time only (one core a member)
    table = table.assign(x=table["cpu_s"].fillna(table["wall_s"]))
    for ax, coef in zip(fig.subplots(1, 2), ("cl", "cd")):
        key = f"test_{coef}_mae"
        ours, before = table[table["budget"] != "before"], table[table["budget"] == "before"]
        ax.plot(ours["x"], ours[key], "o", label="four-seed ensemble")
        ax.plot(before["x"], before[key], "k*", ms=10, label="before: five seeds distilled into one network")
        for i, (_, r) in enumerate(table.sort_values("x").iterrows()):
            ax.annotate(r["budget"], (r["x"], r[key]), textcoords="offset points", xytext=(4, 4 if i % 2 else -10))
        ax.axhline(1.05 * BEFORE[key], color="k", lw=0.8, ls=":", label="issue 23: within 5 % of before")
        ax.axvline(360.0, color="r", lw=0.8, ls=":", label="180 s on both cores (all ROM training)")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("wing training CPU time [s] (in-process, both cores)")
        ax.set_ylabel(f"test {coef.upper()} MAE")
        ax.grid(True, which="both", alpha=0.3)
    fig.axes[0].legend(fontsize=8)
    fig.suptitle("wing model: test accuracy against training time")
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, default=ROOT / "data" / "processed" / "wing")
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "rom_budget")
    parser.add_argument("--budgets", default=",".join(BUDGETS), help=f"comma-separated, of {list(BUDGETS)}")
    parser.add_argument("--seed", type=int, default=42)
    parser.add_argument("--before", action="store_true", help="add the model deployed before this schedule")
    args = parser.parse_args(argv)
    names = [b for b in args.budgets.split(",") if b]
    unknown = [b for b in names if b not in BUDGETS]
    if unknown:
        parser.error(f"unknown budgets {unknown}; choose from {list(BUDGETS)}")
    args.out.mkdir(parents=True, exist_ok=True)
    csv = args.out / "budget.csv"
    rows = [r for r in pd.read_csv(csv).to_dict("records") if r["budget"] not in names] if csv.is_file() else []
    for name in names:
        rows.append(run_budget(name, args.data, args.seed))
        print(f"{name}: {rows[-1]['wall_s']:.0f} s", file=sys.stderr, flush=True)
        pd.DataFrame(rows).to_csv(csv, index=False)  # each budget as soon as it is done
    if args.before:
        rows = [r for r in rows if r["budget"] != "before"] + [{"budget": "before", "wall_s": BEFORE_SECONDS, **BEFORE}]
    table = pd.DataFrame(rows).sort_values("wall_s")
    table.to_csv(csv, index=False)
    plot(table, args.out / "budget.png")
    cols = ["budget", "wall_s", "cpu_s", *BEFORE]
    print(table[[c for c in cols if c in table]].to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    print(json.dumps({"bound_cl_mae": 1.05 * BEFORE["test_cl_mae"], "bound_cd_mae": 1.05 * BEFORE["test_cd_mae"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Accuracy of the wing model against its training time: the seed ensemble and the network distilled from it, trained
at several budgets (members, Adam epochs, L-BFGS steps), scored on the wing test split. Run by hand (not a DVC stage):

    python benchmarks/rom_budget.py [--data data/processed/wing] [--out reports/rom_budget] [--budgets b1,b3]

Each budget is the deployed configuration (conf/model/wing_ensemble.yaml, conf/model/wing.yaml) with the schedule
keys below replaced; ``deployed`` is the committed configuration itself. Writes ``budget.csv`` (one row per budget:
wall and CPU seconds of the ensemble and of the distillation, in-process, without the app's start-up; the test CL /
CD MAE and R^2 of the ensemble and of the distilled network) and ``budget.png`` (test MAE against training time), and
prints the table. ``--today`` adds the configuration before the batched trainer as a point read from
``--today-metrics`` (metrics/evaluate/wing.json) and its measured stage times (``--today-seconds``), not re-run: it
takes an hour.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]

# name -> (teacher overrides, student overrides): the schedule keys only; everything else is the deployed config
BUDGETS: dict[str, tuple[dict, dict]] = {
    "b1": (
        {"ensemble_size": 3, "epochs": 60, "batch_size": 512, "lbfgs_steps": 100},
        {"epochs": 40, "lbfgs_steps": 60, "distill_points": 3000},
    ),
    "b2": (
        {"ensemble_size": 5, "epochs": 100, "batch_size": 512, "lbfgs_steps": 200},
        {"epochs": 60, "lbfgs_steps": 150, "distill_points": 6000},
    ),
    "deployed": ({}, {}),
    "b4": (
        {"ensemble_size": 5, "epochs": 300, "batch_size": 256, "lbfgs_steps": 1000},
        {"epochs": 150, "lbfgs_steps": 600, "distill_points": 10000},
    ),
}


def _model_cfg(name: str, overrides: dict) -> dict:
    from omegaconf import OmegaConf

    def load(n: str) -> dict:
        raw = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "model" / f"{n}.yaml"))
        assert isinstance(raw, dict)
        parents = [d for d in raw.pop("defaults", []) if d != "_self_"]
        merged: dict = {}
        for parent in parents:
            merged.update(load(parent))
        return {**merged, **raw}

    return {**load(name), **overrides}


def _cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)  # the ensemble's worker processes
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def run_budget(name: str, data: Path, seed: int) -> dict:
    from aerorom.data.tables import read_table
    from aerorom.rom.evaluation import evaluate
    from aerorom.rom.train import distill_pirom, fit_ensemble

    teacher_over, student_over = BUDGETS[name]
    train, val, test = (read_table(data, s) for s in ("train", "val", "test"))
    row: dict = {"budget": name, **{f"teacher_{k}": v for k, v in teacher_over.items()}}
    row.update({f"student_{k}": v for k, v in student_over.items()})
    t0, c0 = time.perf_counter(), _cpu_seconds()
    ensemble, _ = fit_ensemble(train, val, _model_cfg("wing_ensemble", teacher_over), seed=seed, progress=False)
    t1, c1 = time.perf_counter(), _cpu_seconds()
    student, _ = distill_pirom(ensemble, train, val, _model_cfg("wing", student_over), seed=seed, progress=False)
    t2, c2 = time.perf_counter(), _cpu_seconds()
    row.update(
        teacher_wall_s=t1 - t0,
        teacher_cpu_s=c1 - c0,
        student_wall_s=t2 - t1,
        student_cpu_s=c2 - c1,
        wall_s=t2 - t0,
        cpu_s=c2 - c0,
        val_objective=ensemble.metrics["val_objective"],
    )
    for who, model in (("teacher", ensemble), ("wing", student)):
        scores = evaluate(model, test)
        for key in ("test_cl_mae", "test_cd_mae", "test_cl_r2", "test_cd_r2"):
            row[f"{who}_{key}"] = scores[key]
    return row


def plot(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.2), layout="constrained")
    for ax, coef, target in zip(fig.subplots(1, 2), ("cl", "cd"), (0.0036, 0.00051)):
        for who, style in (("wing", "o-"), ("teacher", "s--")):
            label = "wing (distilled, deployed)" if who == "wing" else "wing_ensemble (teacher)"
            ax.plot(table["wall_s"], table[f"{who}_test_{coef}_mae"], style, label=label)
        for _, r in table.iterrows():
            ax.annotate(
                r["budget"], (r["wall_s"], r[f"wing_test_{coef}_mae"]), textcoords="offset points", xytext=(4, 4)
            )
        ax.axhline(target, color="k", lw=0.8, ls=":", label=f"issue 23 target {target:g}")
        ax.axvline(180.0, color="r", lw=0.8, ls=":", label="180 s (all ROM training)")
        ax.set_xscale("log")
        ax.set_xlabel("wing training wall time [s] (ensemble + distillation, in-process)")
        ax.set_ylabel(f"test {coef.upper()} MAE")
        ax.grid(True, which="both", alpha=0.3)
    fig.axes[0].legend(fontsize=8)
    fig.suptitle("wing model: test accuracy against training time (2-core machine shared with other jobs)")
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, default=ROOT / "data" / "processed" / "wing")
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "rom_budget")
    parser.add_argument("--budgets", default=",".join(BUDGETS), help=f"comma-separated, of {list(BUDGETS)}")
    parser.add_argument("--seed", type=int, default=42)
    parser.add_argument("--today", action="store_true", help="add the configuration before the batched trainer")
    parser.add_argument("--today-metrics", type=Path, default=ROOT / "metrics" / "evaluate" / "wing.json")
    parser.add_argument(
        "--today-teacher-metrics", type=Path, default=ROOT / "metrics" / "evaluate" / "wing_ensemble.json"
    )
    parser.add_argument("--today-seconds", type=float, nargs=2, default=(2961.0, 950.0), metavar=("TEACHER", "WING"))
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
    if args.today:
        wing, teacher = (json.loads(p.read_text()) for p in (args.today_metrics, args.today_teacher_metrics))
        today = {"budget": "before", "teacher_wall_s": args.today_seconds[0], "student_wall_s": args.today_seconds[1]}
        today["wall_s"] = sum(args.today_seconds)
        for who, scores in (("teacher", teacher), ("wing", wing)):
            today.update({f"{who}_{k}": scores[k] for k in ("test_cl_mae", "test_cd_mae", "test_cl_r2", "test_cd_r2")})
        rows = [r for r in rows if r["budget"] != "before"] + [today]
    table = pd.DataFrame(rows).sort_values("wall_s")
    table.to_csv(csv, index=False)
    plot(table, args.out / "budget.png")
    cols = ["budget", "wall_s", "cpu_s", "teacher_test_cl_mae", "teacher_test_cd_mae", "wing_test_cl_mae"]
    cols += ["wing_test_cd_mae", "wing_test_cl_r2", "wing_test_cd_r2"]
    print(table[[c for c in cols if c in table]].to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

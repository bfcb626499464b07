"""Inference speed of every trained ROM variant under models/, against XFOIL, torch and NeuralFoil. Prints a table.

    python benchmarks/rom_speed.py [--models-dir models] [--batch 100000] [--repeats 7]

Single query: one ``predict(alpha, camber, re)`` on Python floats (the control loop's call), best of ``--repeats``
timeit runs; XFOIL: a cold process solving the same point (NACA 2412, Re 1e6, alpha 5 deg), timed in the same run;
batch: one ``predict`` on ``--batch`` float64 queries inside the model's envelope, per query; torch: the same
network in torch on the CPU (``rom.train.predict_torch``, float64, this process's torch threads); NeuralFoil
xlarge if installed. Each figure gives wall time and, after the slash, the process's CPU time (all threads),
which a shared machine disturbs less. Queries outside a model's envelope are answered as extrapolation.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from aerorom.rom.ensemble import load_model
from aerorom.rom.neuralfoil import kulfan_parameters, neuralfoil_available
from aerorom.rom.speed import SPEED_CASE, time_single_point

ROOT = Path(__file__).resolve().parents[1]


def best(fn, args: tuple, number: int, repeats: int) -> tuple[float, float]:
    """(wall, CPU) seconds per call of ``fn(*args)``: the best of ``repeats`` runs of ``number`` calls."""
    runs = []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(number):
            fn(*args)
        runs.append(((time.perf_counter() - wall) / number, (time.process_time() - cpu) / number))
    return min(runs)


def batch_queries(envelope: dict, n: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(0)
    (a0, a1), (c0, c1), (r0, r1) = (envelope[k] for k in ("alpha_deg", "camber", "re"))
    return rng.uniform(a0, a1, n), rng.uniform(c0, c1, n), np.exp(rng.uniform(np.log(r0), np.log(r1), n))


def torch_predict(model):
    """A function of (a, c, r): the model's networks run in torch, the members' mean (None: physics only)."""
    import torch

    from aerorom.rom.config import ModelConfig
    from aerorom.rom.train import build_network, predict_torch

    members = getattr(model, "members", [model])
    if members[0].state is None:
        return None
    nets = []
    for m in members:
        net = build_network(ModelConfig(**m.config))
        net.load_state_dict({k: torch.from_numpy(v) for k, v in m.state.items()})
        nets.append((net.eval(), m))

    def run(a, c, r):
        with torch.no_grad():
            outs = [predict_torch(net, m, a, c, r) for net, m in nets]
        return np.mean([o[0] for o in outs], axis=0), np.mean([o[1] for o in outs], axis=0)

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models-dir", type=Path, default=ROOT / "models")
    parser.add_argument("--batch", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    folders = sorted(p.parent for p in args.models_dir.glob("*/meta.json")) + sorted(
        p.parent for p in args.models_dir.glob("*/ensemble.json")
    )
    if not folders:
        raise SystemExit(f"no trained models under {args.models_dir}: run aerorom-train model=<variant> first")
    a, c, r = SPEED_CASE["alpha_deg"], SPEED_CASE["camber"], SPEED_CASE["re"]
    xfoil_s = time_single_point(SPEED_CASE["airfoil"], r, a, repeats=args.repeats)
    print(f"XFOIL, cold process, one point: {xfoil_s * 1e3:.1f} ms (median of {args.repeats})\n")
    header = f"{'model':<15} {'single us':>13} {'x XFOIL':>8} {'batch us/q':>12} {'torch us/q':>12}"
    print(header + "\n" + "-" * len(header))
    rows = []
    for folder in folders:
        model = load_model(folder)
        model.outside = "extrapolate"  # the speed case (Re 1e6) lies beyond the paper models' envelope
        single = best(model.predict, (a, c, r), 2000, args.repeats)
        batch = best(model.predict, batch_queries(model.envelope, args.batch), 1, args.repeats)
        rows.append((folder.name, model, single, [x / args.batch * 1e6 for x in batch]))
    # torch last: its OpenMP threads keep spinning after a call and would slow the NumPy figures down
    for name, model, single, per_query in rows:
        run_torch = torch_predict(model)
        torch_t = best(run_torch, batch_queries(model.envelope, args.batch), 1, 3) if run_torch else None
        print(row(name, single, xfoil_s, per_query, torch_t and [x / args.batch * 1e6 for x in torch_t]))
    if neuralfoil_available():
        import neuralfoil as nf

        def run_nf(alpha, re):
            return nf.get_aero_from_kulfan_parameters(kulfan, alpha=alpha, Re=re, model_size="xlarge")

        kulfan = kulfan_parameters(SPEED_CASE["airfoil"])
        nf_single = best(run_nf, (a, r), 200, 3)
        qa, _, qr = batch_queries({"alpha_deg": (-5, 15), "camber": (0, 0), "re": (2e5, 2e6)}, args.batch)
        nf_batch = best(run_nf, (qa, qr), 1, 3)
        print(row("NeuralFoil xl", nf_single, xfoil_s, [x / args.batch * 1e6 for x in nf_batch], None))


def row(name: str, single, xfoil_s: float, batch_us, torch_us) -> str:
    """One line of the table: single query wall/CPU [us], x XFOIL, batch wall/CPU [us/query], torch's."""
    torch_text = "-" if torch_us is None else f"{torch_us[0]:.2f}/{torch_us[1]:.2f}"
    return (
        f"{name:<15} {single[0] * 1e6:>6.1f}/{single[1] * 1e6:<6.1f} {xfoil_s / single[0]:>8.0f} "
        f"{batch_us[0]:>5.2f}/{batch_us[1]:<6.2f} {torch_text:>12}"
    )


if __name__ == "__main__":
    main()

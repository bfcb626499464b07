"""Batch throughput of the PI-ROM inference (``forward.StackedForward``) against a roofline-style bound, the same
batch through torch on CPU and NeuralFoil; single-query and first-call latency. Figures, not pass/fail.

    python benchmarks/rom_throughput.py --model-dir models/iteration2 [--model-dir models/tuned ...]
        [--ensemble models/seed42 models/seed1 ...] --out reports/throughput
        [--sizes 1,100,10000,1000000] [--repeats 5] [--neuralfoil-max 100000] [--threads N]

Prints a table and the issue's targets, writes ``rom_throughput.json`` (aerorom.io.write_json) and
``rom_throughput.png`` (queries/s against batch size, log-log) into ``--out``. Every timing is the best of
``--repeats`` runs (the machine is shared: the load average is recorded beside the figures). The roofline is
``FLOPs/query / matmul rate + activations/query / activation rate``, divided by the threads used, with both rates
measured here on the kernel's own shapes (one thread each); "of bound" is bound time / measured time.
"CPU/bnd" compares the one-thread bound with the CPU time per query (summed over threads), which stays
meaningful when other jobs share the cores. A batch of one is the scalar path (as in ``PIROM.predict``).
Peak memory is tracemalloc's peak during one call, above what was allocated before it (inputs excluded).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
import timeit
import tracemalloc
from functools import partial
from pathlib import Path

import numpy as np

from aerorom import io
from aerorom.rom import PIROM
from aerorom.rom import forward as fw

ROOT = Path(__file__).resolve().parents[1]
CASE = {"airfoil": "NACA2412", "camber": 0.02, "re": 1e6, "alpha_deg": 5.0}  # = rom.speed.SPEED_CASE


def best_seconds(fn, number: int, repeats: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeats)) / number


def timed(fn, repeats: int, budget_s: float = 0.05) -> tuple[float, float]:
    """Best wall and best CPU seconds per call of ``fn()`` over ``repeats`` runs of about ``budget_s`` each (after
    a warm-up call). CPU time is summed over threads; on a loaded machine it shows what the work costs when it
    gets a core (wall time then includes waiting for one)."""
    t = time.perf_counter()
    fn()
    number = max(1, int(budget_s / max(time.perf_counter() - t, 1e-7)))
    walls, cpus = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        for _ in range(number):
            fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return min(walls) / number, min(cpus) / number


def peak_bytes(fn) -> int:
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        fn()
        return tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()


def queries(envelope: dict, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(*envelope["alpha_deg"], n),
        rng.uniform(*envelope["camber"], n),
        np.exp(rng.uniform(*np.log(envelope["re"]), n)),
    )


# --------------------------------------------------------------------------------------------- machine rates
def machine_rates(stack: fw.StackedForward, repeats: int) -> dict:
    """One thread's matmul GFLOP/s on the kernel's hidden-layer shape and activation ns per value (chunk-sized,
    contiguous, in place), for the stack's dtype."""
    rng = np.random.default_rng(1)
    dt, c, h = stack.dtype, stack.block_cols, stack.width
    rows = stack.chunk_rows
    w = stack._hidden[-1] if stack.depth else stack._last
    h_in = rng.standard_normal((rows // c, *w.shape[:-2], w.shape[-1], c)).astype(dt)
    out = np.empty((rows // c, *w.shape[:-1], c), dt)
    t_mm = best_seconds(lambda: np.matmul(w, h_in, out=out), 20, repeats)
    gflops = 2 * w.size * rows / t_mm / 1e9
    act_ns = float("nan")
    if stack.depth:
        v = rng.uniform(-3, 3, (stack.n_members, 2, h + 1, rows)).astype(dt)
        scratch = np.empty_like(v)
        fresh = v.copy()

        def act():
            np.copyto(v, fresh)
            stack._act(v, scratch)

        t_act = best_seconds(act, 20, repeats) - best_seconds(lambda: np.copyto(v, fresh), 20, repeats)
        act_ns = t_act / v.size * 1e9
    return {"matmul_gflops": gflops, "activation_ns": act_ns}


def roofline_us(stack: fw.StackedForward, rates: dict, threads: int) -> float:
    t = stack.flops_per_query / (rates["matmul_gflops"] * 1e9)
    if stack.depth:
        t += stack.activations_per_query * rates["activation_ns"] * 1e-9
    return t / threads * 1e6


# --------------------------------------------------------------------------------------------- subjects
class Subject:
    """One deployed variant: a PIROM, or a seed ensemble (mean of K PIROMs) evaluated by one StackedForward."""

    def __init__(self, name: str, roms: list[PIROM]):
        self.name, self.roms = name, roms
        self.envelope = roms[0].envelope

    def stack(self, dtype) -> fw.StackedForward:
        if len(self.roms) == 1 and np.dtype(dtype) == np.float64:
            return self.roms[0].forward.stacked
        return fw.StackedForward([r.forward for r in self.roms], dtype=dtype)

    def batch_fn(self, dtype, threads):
        if len(self.roms) == 1 and np.dtype(dtype) == np.float64 and threads is None:
            return self.roms[0].predict  # the public path, with its input checks
        stack = self.stack(dtype)
        physics, flags = [r.physics for r in self.roms], [r.positive_drag for r in self.roms]
        return lambda a, c, r: stack.predict(a, c, r, physics, flags, threads=threads)

    def single_fn(self):
        if len(self.roms) == 1:
            return self.roms[0].predict
        roms = self.roms
        k = len(roms)

        def mean(a, c, r):  # what an ensemble's scalar path would do: members' scalar paths, averaged
            pairs = [m.predict(a, c, r) for m in roms]
            return sum(p[0] for p in pairs) / k, sum(p[1] for p in pairs) / k

        return mean

    def torch_fn(self, dtype):
        import torch

        from aerorom.rom.config import ModelConfig
        from aerorom.rom.train import build_network, predict_torch

        nets = []
        for rom in self.roms:
            net = build_network(ModelConfig(**rom.config))
            net.load_state_dict({k: torch.from_numpy(v) for k, v in rom.state.items()})
            nets.append(net if dtype == np.float64 else net.float())

        def run(a, c, r):
            if dtype == np.float64:
                outs = [predict_torch(net, rom, a, c, r) for net, rom in zip(nets, self.roms)]
            else:  # predict_torch feeds float64 features; a float32 network needs float32 input
                outs = [_predict_torch_f32(net, rom, a, c, r) for net, rom in zip(nets, self.roms)]
            return sum(o[0] for o in outs) / len(outs), sum(o[1] for o in outs) / len(outs)

        return run


def _predict_torch_f32(net, rom, a, c, r):
    import torch

    from aerorom.rom.features import apply_residuals, build_features

    cl_phys, cd_phys = rom.physics.predict(a, c, r)
    s = rom.scalers
    x = (build_features(s["feature_names"], a, c, r, cl_phys) - np.asarray(s["feature_mean"])) / np.asarray(
        s["feature_std"]
    )
    with torch.no_grad():
        out = net(torch.from_numpy(x.astype(np.float32))).numpy().astype(np.float64)
    return apply_residuals(
        cl_phys, cd_phys, out * np.asarray(s["target_std"]) + np.asarray(s["target_mean"]), rom.positive_drag
    )


# --------------------------------------------------------------------------------------------- measurements
def first_call(model_dir: Path) -> dict:
    """Fresh process: load, then time the first, second and 1000th single query (run via --first-call)."""
    code = [sys.executable, str(Path(__file__).resolve()), "--first-call", str(model_dir)]
    out = subprocess.run(code, capture_output=True, text=True, check=True, env=os.environ.copy())
    return json.loads(out.stdout.strip().splitlines()[-1])


def _first_call_child(model_dir: str) -> None:
    t = time.perf_counter()
    rom = PIROM.load(model_dir)
    load_s = time.perf_counter() - t
    a, c, r = CASE["alpha_deg"], CASE["camber"], CASE["re"]
    times = []
    for i in range(1000):
        t = time.perf_counter()
        rom.predict(a + 1e-3 * i, c, r)
        times.append(time.perf_counter() - t)
    t = time.perf_counter()
    rom.predict(np.full(20000, a), np.full(20000, c), np.full(20000, r))
    first_batch = time.perf_counter() - t
    print(
        json.dumps(
            {
                "load_ms": load_s * 1e3,
                "first_us": times[0] * 1e6,
                "second_us": times[1] * 1e6,
                "steady_median_us": float(np.median(times[100:])) * 1e6,
                "first_batch_20k_us_per_query": first_batch / 20000 * 1e6,
            }
        )
    )


def neuralfoil_fn():
    from aerorom.rom import neuralfoil as nfm

    if not nfm.neuralfoil_available():
        return None
    import neuralfoil as nf

    kulfan = nfm.kulfan_parameters(CASE["airfoil"])  # the comparison airfoil of rom.speed.speed_benchmark

    def run(a, c, r):
        return nf.get_aero_from_kulfan_parameters(kulfan, alpha=a, Re=r, n_crit=9.0, model_size="xlarge")

    return run


def measure(subjects: list[Subject], sizes: list[int], repeats: int, nf_max: int, threads: int | None) -> dict:
    rows, single = [], {}
    nf = neuralfoil_fn()
    big = max(sizes)
    for subject in subjects:
        a_all, c_all, r_all = queries(subject.envelope, big)
        fn1 = subject.single_fn()
        q = (CASE["alpha_deg"], CASE["camber"], CASE["re"])
        fn1(*q)
        wall, cpu = timed(partial(fn1, *q), repeats, 0.1)
        single[subject.name] = {"single_query_us": wall * 1e6, "single_query_cpu_us": cpu * 1e6}
        torch_fns = {dt: subject.torch_fn(dt) for dt in (np.float64, np.float32)}
        for dtype in (np.float64, np.float32):
            stack = subject.stack(dtype)
            rates = machine_rates(stack, repeats)
            fn = subject.batch_fn(dtype, threads)
            for n in sizes:
                a, c, r = a_all[:n], c_all[:n], r_all[:n]
                if n == 1:  # a batch of one goes through the scalar path (PIROM.predict does so up to 6 rows)
                    t, t_cpu = wall, cpu
                    peak = peak_bytes(partial(fn1, *q))
                else:
                    t, t_cpu = (x / n for x in timed(partial(fn, a, c, r), repeats))
                    peak = peak_bytes(partial(fn, a, c, r))
                used = (
                    1
                    if n < 2 * fw.ROWS_PER_THREAD_MIN
                    else min(fw.default_threads() if threads is None else threads, n // fw.ROWS_PER_THREAD_MIN)
                )
                t_torch = timed(partial(torch_fns[dtype], a, c, r), max(1, min(repeats, 3)))[0] / n
                t_nf = float("nan")
                if nf is not None and n <= nf_max and dtype == np.float64:
                    t_nf = timed(partial(nf, a, c, r), max(1, min(repeats, 3)))[0] / n
                bound = roofline_us(stack, rates, used)
                bound_1 = roofline_us(stack, rates, 1)
                rows.append(
                    {
                        "variant": subject.name,
                        "dtype": np.dtype(dtype).name,
                        "batch": n,
                        "us_per_query": t * 1e6,
                        "cpu_us_per_query": t_cpu * 1e6,
                        "queries_per_s": 1 / t,
                        "peak_mb": peak / 1e6,
                        "threads": used,
                        "roofline_us": bound,
                        "of_roofline": bound / (t * 1e6),
                        "roofline_1thread_us": bound_1,
                        "of_roofline_cpu": bound_1 / (t_cpu * 1e6),
                        "flops_per_query": stack.flops_per_query,
                        "activations_per_query": stack.activations_per_query,
                        "matmul_gflops_1thread": rates["matmul_gflops"],
                        "activation_ns_1thread": rates["activation_ns"],
                        "achieved_gflops": stack.flops_per_query / t / 1e9,
                        "torch_us_per_query": t_torch * 1e6,
                        "neuralfoil_us_per_query": t_nf * 1e6,
                    }
                )
                print(
                    f"  {subject.name:>14s} {np.dtype(dtype).name} N={n:<8d} {t * 1e6:8.3f} us/query "
                    f"(CPU {t_cpu * 1e6:.3f}) "
                    f"(roofline {bound:.3f}) torch {t_torch * 1e6:.3f} NeuralFoil {t_nf * 1e6:.2f} "
                    f"peak {peak / 1e6:.1f} MB",
                    flush=True,
                )
    return {"rows": rows, "single": single}


# --------------------------------------------------------------------------------------------- output
def print_table(rows: list[dict]) -> None:
    head = (
        f"{'variant':>14s} {'dtype':>7s} {'batch':>8s} {'us/query':>9s} {'CPU us':>7s} {'Mq/s':>7s} "
        f"{'peak MB':>8s} {'thr':>3s} "
        f"{'roofline':>8s} {'of bound':>8s} {'CPU/bnd':>7s} {'GFLOP/s':>8s} {'torch us':>9s} {'NeuralFoil us':>13s}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        nf = "" if math.isnan(r["neuralfoil_us_per_query"]) else f"{r['neuralfoil_us_per_query']:.3f}"
        print(
            f"{r['variant']:>14s} {r['dtype']:>7s} {r['batch']:>8d} {r['us_per_query']:9.3f} "
            f"{r['cpu_us_per_query']:7.3f} "
            f"{r['queries_per_s'] / 1e6:7.2f} {r['peak_mb']:8.2f} {r['threads']:3d} {r['roofline_us']:8.3f} "
            f"{r['of_roofline']:8.0%} {r['of_roofline_cpu']:7.0%} {r['achieved_gflops']:8.1f} "
            f"{r['torch_us_per_query']:9.3f} {nf:>13s}"
        )


def targets(result: dict) -> list[str]:
    lines = []
    for r in result["rows"]:
        if r["batch"] >= 10_000:
            ok = r["us_per_query"] <= 0.3
            lines.append(
                f"{r['variant']} {r['dtype']} N={r['batch']}: {r['us_per_query']:.3f} us/query <= 0.3 "
                f"{'ok' if ok else 'MISS'}"
            )
        if r["batch"] >= 1_000_000:
            ok = r["peak_mb"] < 200
            lines.append(
                f"{r['variant']} {r['dtype']} N={r['batch']}: peak {r['peak_mb']:.1f} MB < 200 {'ok' if ok else 'MISS'}"
            )
    for name, s in result["single"].items():
        lines.append(
            f"{name} single query {s['single_query_us']:.2f} us (CPU {s['single_query_cpu_us']:.2f}) <= 3 "
            f"{'ok' if s['single_query_us'] <= 3 else 'MISS'}"
        )
        if "first_call" in s:
            f = s["first_call"]
            lines.append(
                f"{name} after load: first call {f['first_us']:.1f} us, second {f['second_us']:.1f} us, "
                f"steady median {f['steady_median_us']:.2f} us"
            )
    return lines


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.5, 5.5))
    ax = fig.add_subplot(1, 1, 1)
    groups = {}
    for r in rows:
        groups.setdefault((r["variant"], r["dtype"]), []).append(r)
    colours = matplotlib.colormaps["tab10"]
    for i, ((variant, dtype), rs) in enumerate(groups.items()):
        rs = sorted(rs, key=lambda r: r["batch"])
        n = [r["batch"] for r in rs]
        style = "-" if dtype == "float64" else "--"
        ax.plot(
            n,
            [r["queries_per_s"] for r in rs],
            style,
            marker="o",
            color=colours(i % 10),
            label=f"{variant} {dtype} (NumPy)",
        )
        ax.plot(
            n,
            [1e6 / r["roofline_us"] for r in rs],
            ":",
            color=colours(i % 10),
            alpha=0.6,
            label=f"{variant} {dtype} roofline",
        )
        ax.plot(
            n,
            [1e6 / r["torch_us_per_query"] for r in rs],
            style,
            marker="x",
            color=colours(i % 10),
            alpha=0.45,
            label=f"{variant} {dtype} torch CPU",
        )
    nf = sorted(
        {r["batch"]: r["neuralfoil_us_per_query"] for r in rows if not math.isnan(r["neuralfoil_us_per_query"])}.items()
    )
    if nf:
        ax.plot([k for k, _ in nf], [1e6 / v for _, v in nf], "-", marker="s", color="black", label="NeuralFoil xlarge")
    ax.axhline(1e6 / 0.3, color="grey", lw=0.8, ls="-.", label="target 0.3 us/query")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("batch size (queries)")
    ax.set_ylabel("queries per second")
    ax.set_title(f"PI-ROM batch throughput ({os.cpu_count()} cores, shared; load {os.getloadavg()[0]:.1f})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6.5, ncol=2, loc="lower right")
    io.save_figure(path, fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model-dir", type=Path, action="append", help="a saved PIROM (repeatable)")
    parser.add_argument("--ensemble", type=Path, nargs="+", default=[], help="PIROMs averaged as one seed ensemble")
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "throughput")
    parser.add_argument("--sizes", default="1,100,10000,1000000")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--neuralfoil-max", type=int, default=100_000, help="largest NeuralFoil batch (memory)")
    parser.add_argument("--threads", type=int, default=None, help="threads of the batch path (default: BLAS's)")
    parser.add_argument("--first-call", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.first_call:
        _first_call_child(args.first_call)
        return
    model_dirs = args.model_dir or [ROOT / "models" / "iteration2"]
    subjects = [Subject(d.name, [PIROM.load(d)]) for d in model_dirs]
    if args.ensemble:
        subjects.append(Subject(f"ensemble-{len(args.ensemble)}", [PIROM.load(d) for d in args.ensemble]))
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    load_before = os.getloadavg()
    print(
        f"{os.cpu_count()} cores, load average {load_before[0]:.2f} (shared machine: best of {args.repeats}); "
        f"NumPy {np.__version__}, batch threads {fw.default_threads() if args.threads is None else args.threads}"
    )
    result = measure(subjects, sizes, args.repeats, args.neuralfoil_max, args.threads)
    for d in model_dirs:
        result["single"][d.name]["first_call"] = first_call(d)
    result["machine"] = {
        "cores": os.cpu_count(),
        "load_before": load_before,
        "load_after": os.getloadavg(),
        "numpy": np.__version__,
        "batch_threads": fw.default_threads(),
    }
    print()
    print_table(result["rows"])
    print("\nTargets:")
    for line in targets(result):
        print("  " + line)
    print(f"\nload average before {load_before[0]:.2f}, after {os.getloadavg()[0]:.2f}")
    io.write_json(args.out / "rom_throughput.json", result)
    plot(result["rows"], args.out / "rom_throughput.png")
    print(f"wrote {args.out / 'rom_throughput.json'} and {args.out / 'rom_throughput.png'}")


if __name__ == "__main__":
    main()

"""Batch throughput of the PI-ROM inference (``forward.StackedForward``) against a roofline-style bound, the same
batch through torch on CPU and NeuralFoil; single-query and first-call latency; the issue's targets. Figures, not
pass/fail (the exit status is 0 whether targets are met or not, so a pipeline stage records them either way).

    python benchmarks/rom_throughput.py --model-dir models/iteration2 --model-dir models/wing ... --out DIR
        [--ensemble models/a models/b ...] [--sizes 1,100,10000,1000000] [--repeats 5] [--budget 2]
        [--torch-max 100000] [--neuralfoil-max 10000] [--threads N]

``--model-dir`` takes a PIROM folder or a seed-ensemble folder (detected by its manifest, as ``load_model`` does);
``--ensemble`` averages separately saved PIROMs as one ad-hoc ensemble. Without ``--model-dir`` every deployed
variant under ``models/`` that exists is measured. Writes ``rom_throughput.json`` (aerorom.io.write_json) and
``rom_throughput.png`` (queries/s against batch size, log-log) into ``--out``; nothing else.

An ensemble's batch figures are of its fused path, ``model._stack.predict`` after the public input check (one
StackedForward over all members: physics once, every member's network in the same kernel call per chunk,
bounded memory); ``PIROMEnsemble.predict`` on arrays (the public path: its input checks, then that pass in
float64) is reported beside them. float32 rows are ``StackedForward.astype(np.float32)``, the opt-in fast path
(a model's ``batch_dtype = "float32"``).

Every timing is the best of up to ``--repeats`` runs, fewer when one call is long (``--budget`` seconds per
measurement; the machine is shared: the load average is recorded beside the figures); CPU time (summed over
threads) is reported too, as it stays meaningful when other jobs share the cores. The roofline is
``FLOPs/query / matmul rate + activations/query / activation rate``, divided by the threads used: the matmul
rate is one thread's best GEMM rate here (a 1024^3 BLAS matmul on one thread), the activation rate that of the
batch kernel's own pass on a tile's buffer (one thread); "of bound" is bound time / measured time, "CPU/bnd" the
one-thread bound over CPU time per query. Beside it, ``flops_at_peak_gemm_us`` is a model's FLOPs at the
machine's best GEMM rate on all cores (a 1024^3 matmul): no evaluator of those weights in that dtype can be
faster here, whatever its activations cost. A batch of one is the scalar path (as in ``PIROM.predict``).
Peak memory is tracemalloc's peak during one call, above what was allocated before it (inputs excluded).
"""

from __future__ import annotations

import argparse
import gc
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
from aerorom.rom import PIROM, kernels
from aerorom.rom import forward as fw
from aerorom.rom.ensemble import PIROMEnsemble, is_ensemble, load_model
from aerorom.rom.query import check_query

ROOT = Path(__file__).resolve().parents[1]
CASE = {"airfoil": "NACA2412", "camber": 0.02, "re": 1e6, "alpha_deg": 5.0}  # = rom.speed.SPEED_CASE


def single_case(envelope: dict) -> tuple[float, float, float]:
    """CASE moved into the model's envelope: the single query timed is the in-envelope fast path (the source
    study's Re 1e6 lies outside the paper models' envelope, where predict() refuses by default)."""
    return tuple(  # type: ignore[return-value]
        min(max(float(CASE[k]), envelope[k][0]), envelope[k][1]) for k in ("alpha_deg", "camber", "re")
    )


# the default subjects under models/
DEPLOYED = ("physics", "iteration1", "iteration2", "tuned", "wing_ensemble", "wing")
BATCH_TARGET_US, BATCH_TARGET_MIN, SINGLE_TARGET_US, PEAK_TARGET_MB = 0.3, 10_000, 3.0, 200.0


def best_seconds(fn, number: int, repeats: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeats)) / number


def timed(fn, repeats: int, budget_s: float = 0.05, total_s: float = 2.0) -> tuple[float, float]:
    """Best wall and best CPU seconds per call of ``fn()`` over up to ``repeats`` runs of about ``budget_s`` each
    (after a warm-up call), fewer runs if that would take over ``total_s``. CPU time is summed over threads; on a
    loaded machine it shows what the work costs when it gets a core (wall time then includes waiting for one)."""
    t, c = time.perf_counter(), time.process_time()
    fn()
    once = max(time.perf_counter() - t, 1e-7)
    if 2 * once > total_s:  # one call fills the budget: this (already warm: same chunk shapes) call is the figure
        return once, time.process_time() - c
    number = max(1, int(budget_s / once))
    repeats = max(1, min(repeats, int(total_s / (once * number))))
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
    """One thread's best matmul GFLOP/s (BLAS on a 1024^3 product, limited to one thread) and the batch kernel's
    activation ns per value (its own pass, ``kernels._activate``, over one tile's buffer as the kernel holds it in
    L1), in the stack's dtype: the rates a register-tiled kernel on one core is bounded by."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        gflops = peak_gemm_gflops(stack.dtype, repeats)
    act_ns = float("nan")
    if stack.depth:
        rng = np.random.default_rng(1)
        size = stack.width * stack.tile
        fresh = rng.uniform(-3, 3, size).astype(stack.dtype)
        v = fresh.copy()
        code = kernels.ACTIVATION_CODES[stack.activation_name]
        passes = 2000

        def act():
            for _ in range(passes):
                kernels._activate(v, size, code)
                # the values stay in range: tanh maps [-3, 3] into (-1, 1), which the next pass maps into itself

        t_act = best_seconds(act, 1, repeats)
        act_ns = t_act / (passes * size) * 1e9
    return {"matmul_gflops": gflops, "activation_ns": act_ns}


# The machine's best GEMM rate: a large square matmul on BLAS's own threads (all cores), the most arithmetic
# NumPy's BLAS gets out of this machine. A model's FLOPs at that rate are a floor no evaluator of these weights
# beats here in that dtype, whatever its activations and glue cost.
PEAK_GEMM_SIZE = 1024


def peak_gemm_gflops(dtype, repeats: int) -> float:
    """GFLOP/s of a (1024 x 1024) @ (1024 x 1024) matmul in ``dtype`` on BLAS's current threads."""
    rng = np.random.default_rng(2)
    a, b = (rng.standard_normal((PEAK_GEMM_SIZE, PEAK_GEMM_SIZE)).astype(dtype) for _ in range(2))
    out = np.empty_like(a)
    t = best_seconds(lambda: np.matmul(a, b, out=out), 10, repeats)
    return 2 * PEAK_GEMM_SIZE**3 / t / 1e9


def roofline_us(stack: fw.StackedForward, rates: dict, threads: int) -> float:
    t = stack.flops_per_query / (rates["matmul_gflops"] * 1e9)
    if stack.depth:
        t += stack.activations_per_query * rates["activation_ns"] * 1e-9
    return t / threads * 1e6


# --------------------------------------------------------------------------------------------- subjects
class Subject:
    """One deployed variant: a PIROM, or a seed ensemble (the mean of K PIROMs, one StackedForward for all)."""

    def __init__(self, name: str, model: PIROM | PIROMEnsemble, folder: Path | None = None):
        self.name, self.model, self.folder = name, model, folder
        self.ensemble = isinstance(model, PIROMEnsemble)
        self.roms: list[PIROM] = list(model.members) if isinstance(model, PIROMEnsemble) else [model]
        self.envelope = model.envelope
        self.has_network = all(r.forward is not None for r in self.roms)

    def stack(self, dtype) -> fw.StackedForward | None:
        if not self.has_network:
            return None
        model = self.model
        base = model._stack if isinstance(model, PIROMEnsemble) else model.forward.stacked  # type: ignore[union-attr]
        return base.astype(dtype)

    def batch_fn(self, dtype, threads):
        model = self.model
        if not self.has_network or (not self.ensemble and np.dtype(dtype) == np.float64 and threads is None):
            return model.predict  # the public path, with its input checks
        stack = self.stack(dtype)
        assert stack is not None
        shared = getattr(model, "physics", None)
        physics = shared if shared is not None else [r.physics for r in self.roms]
        flags = [r.positive_drag for r in self.roms]

        def run(a, c, r):  # predict()'s input check, then the fused path
            a, c, r = (v.ravel() for v in check_query(a, c, r))
            return stack.predict(a, c, r, physics, flags, threads=threads)

        return run

    def single_fn(self):
        return self.model.predict

    def torch_fn(self, dtype):
        import torch

        from aerorom.rom.config import ModelConfig
        from aerorom.rom.train import build_network, predict_torch

        nets = []
        for rom in self.roms:
            net = build_network(ModelConfig(**rom.config))
            net.load_state_dict({k: torch.from_numpy(v) for k, v in (rom.state or {}).items()})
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
FIRST_CALL_RUNS = 3  # fresh processes per model; each figure is their median (one call is one noisy sample)


def first_call(model_dir: Path) -> dict:
    """Fresh processes: load, then time the first, second and later single queries (run via --first-call)."""
    code = [sys.executable, str(Path(__file__).resolve()), "--first-call", str(model_dir)]
    runs = []
    for _ in range(FIRST_CALL_RUNS):
        out = subprocess.run(code, capture_output=True, text=True, check=True, env=os.environ.copy(), timeout=300)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return {key: float(np.median([run[key] for run in runs])) for key in runs[0]} | {"runs": len(runs)}


def _first_call_child(model_dir: str) -> None:
    """Time the first single queries after load. The first two are timed in straight-line code right after load:
    a timing loop's own first pass (its bytecode not yet specialised) costs ~3 us, and building the queries
    beforehand would evict from the caches what load left there. The garbage collector is off, as ``timeit`` has
    it for the steady figures (a collection falling into the first call, 40-100 us after torch's import, is not
    the model's)."""
    gc.disable()
    try:
        clock = time.perf_counter
        t = clock()
        rom = load_model(model_dir)
        load_s = clock() - t
        a, c, r = single_case(rom.envelope)
        t = clock()
        rom.predict(a, c, r)
        first = clock() - t
        t = clock()
        rom.predict(a + 1e-3, c, r)
        second = clock() - t
        steady = [0.0] * 1000
        for i in range(len(steady)):
            t = clock()
            rom.predict(a + 1e-3 * i, c, r)
            steady[i] = clock() - t
        t = clock()
        rom.predict(np.full(20000, a), np.full(20000, c), np.full(20000, r))
        first_batch = clock() - t
    finally:
        gc.enable()
    print(
        json.dumps(
            {
                "load_ms": load_s * 1e3,
                "first_us": first * 1e6,
                "second_us": second * 1e6,
                "steady_median_us": float(np.median(steady[100:])) * 1e6,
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


def measure(subjects: list[Subject], sizes: list[int], opts: argparse.Namespace) -> dict:
    rows: list[dict] = []
    single: dict[str, dict] = {}
    deployed: dict[str, dict] = {}
    repeats, threads, total = opts.repeats, opts.threads, opts.budget
    nf = neuralfoil_fn()
    big = max(sizes)
    gemm_peak: dict[str, float] = {}  # the best GEMM rate per dtype, measured once
    for subject in subjects:
        q = single_case(subject.envelope)
        a_all, c_all, r_all = queries(subject.envelope, big)
        fn1 = subject.single_fn()
        wall, cpu = timed(partial(fn1, *q), repeats, 0.1, total)
        single[subject.name] = {"single_query_us": wall * 1e6, "single_query_cpu_us": cpu * 1e6}
        if subject.ensemble:  # PIROMEnsemble.predict on arrays: its input checks, then the fused stacked pass
            deployed[subject.name] = {
                str(n): timed(partial(subject.model.predict, a_all[:n], c_all[:n], r_all[:n]), repeats, 0.05, total)[0]
                / n
                * 1e6
                for n in sizes
                if 1 < n <= opts.deployed_max
            }
        dtypes = (np.float64, np.float32) if subject.has_network else (np.float64,)
        torch_fns = {dt: subject.torch_fn(dt) for dt in dtypes} if subject.has_network else {}
        for dtype in dtypes:
            stack = subject.stack(dtype)
            rates = machine_rates(stack, repeats) if stack is not None else None
            key = np.dtype(dtype).name
            if key not in gemm_peak:
                gemm_peak[key] = peak_gemm_gflops(dtype, repeats)
            fn = subject.batch_fn(dtype, threads)
            for n in sizes:
                a, c, r = a_all[:n], c_all[:n], r_all[:n]
                if n == 1:  # a batch of one goes through the scalar path (PIROM.predict does so up to 6 rows)
                    t, t_cpu = wall, cpu
                    peak = peak_bytes(partial(fn1, *q))
                else:
                    t, t_cpu = (x / n for x in timed(partial(fn, a, c, r), repeats, 0.05, total))
                    peak = peak_bytes(partial(fn, a, c, r))
                used = (
                    1
                    if n < 2 * fw.ROWS_PER_THREAD_MIN
                    else min(fw.default_threads() if threads is None else threads, n // fw.ROWS_PER_THREAD_MIN)
                )
                nan = float("nan")
                t_torch = nan
                if dtype in torch_fns and n <= opts.torch_max:
                    t_torch = timed(partial(torch_fns[dtype], a, c, r), max(1, min(repeats, 3)), 0.05, total)[0] / n
                t_nf = nan
                if nf is not None and n <= opts.neuralfoil_max and dtype == np.float64:
                    t_nf = timed(partial(nf, a, c, r), max(1, min(repeats, 3)), 0.05, total)[0] / n
                bound = roofline_us(stack, rates, used) if stack is not None and rates is not None else nan
                bound_1 = roofline_us(stack, rates, 1) if stack is not None and rates is not None else nan
                flops = stack.flops_per_query if stack is not None else 0
                floor_us = flops / (gemm_peak[key] * 1e9) * 1e6 if flops else nan
                rows.append(
                    {
                        "variant": subject.name,
                        "ensemble_members": len(subject.roms) if subject.ensemble else 0,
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
                        "peak_gemm_gflops": gemm_peak[key],
                        "flops_at_peak_gemm_us": floor_us,
                        "of_roofline_cpu": bound_1 / (t_cpu * 1e6),
                        "flops_per_query": stack.flops_per_query if stack is not None else 0,
                        "activations_per_query": stack.activations_per_query if stack is not None else 0,
                        "matmul_gflops_1thread": rates["matmul_gflops"] if rates else nan,
                        "activation_ns_1thread": rates["activation_ns"] if rates else nan,
                        "achieved_gflops": (stack.flops_per_query if stack is not None else 0) / t / 1e9,
                        "torch_us_per_query": t_torch * 1e6,
                        "neuralfoil_us_per_query": t_nf * 1e6,
                    }
                )
                print(
                    f"  {subject.name:>14s} {np.dtype(dtype).name} N={n:<8d} {t * 1e6:8.3f} us/query "
                    f"(CPU {t_cpu * 1e6:.3f}) (roofline {bound:.3f}) torch {t_torch * 1e6:.3f} "
                    f"NeuralFoil {t_nf * 1e6:.2f} peak {peak / 1e6:.1f} MB",
                    flush=True,
                )
    return {"rows": rows, "single": single, "ensemble_predict_today_us_per_query": deployed}


def float32_error(subjects: list[Subject], n: int = 200_000) -> dict:
    """Max |float32 - float64| of the batch path on random in-envelope queries: CL absolute, CD relative."""
    out = {}
    for subject in subjects:
        if not subject.has_network:
            continue
        a, c, r = queries(subject.envelope, n, seed=3)
        cl64, cd64 = subject.batch_fn(np.float64, None)(a, c, r)
        cl32, cd32 = subject.batch_fn(np.float32, None)(a, c, r)
        out[subject.name] = {
            "max_abs_cl": float(np.abs(cl32 - cl64).max()),
            "max_rel_cd": float((np.abs(cd32 - cd64) / np.abs(cd64)).max()),
        }
    return out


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


def _ok(good: bool) -> str:
    return "ok" if good else "MISS"


def targets(result: dict) -> list[str]:
    lines = []
    for r in result["rows"]:
        if r["batch"] >= BATCH_TARGET_MIN:
            bound = (
                ""
                if math.isnan(r["roofline_us"])
                else f" (roofline {r['roofline_us']:.3f}; its FLOPs alone at the machine's best GEMM rate "
                f"{r['flops_at_peak_gemm_us']:.3f})"
            )
            lines.append(
                f"{r['variant']} {r['dtype']} N={r['batch']}: {r['us_per_query']:.3f} us/query "
                f"(CPU {r['cpu_us_per_query']:.3f}) <= {BATCH_TARGET_US}{bound} "
                f"{_ok(r['us_per_query'] <= BATCH_TARGET_US)}"
            )
        if r["batch"] >= 1_000_000:
            lines.append(
                f"{r['variant']} {r['dtype']} N={r['batch']}: peak {r['peak_mb']:.1f} MB < {PEAK_TARGET_MB:.0f} "
                f"{_ok(r['peak_mb'] < PEAK_TARGET_MB)}"
            )
    for name, s in result["single"].items():
        lines.append(
            f"{name} single query {s['single_query_us']:.2f} us (CPU {s['single_query_cpu_us']:.2f}) "
            f"<= {SINGLE_TARGET_US} {_ok(s['single_query_us'] <= SINGLE_TARGET_US)}"
        )
        if "first_call" in s:
            f = s["first_call"]
            lines.append(
                f"{name} after load: first call {f['first_us']:.1f} us, second {f['second_us']:.1f} us, "
                f"steady median {f['steady_median_us']:.2f} us"
            )
    for name, by_n in result.get("ensemble_predict_today_us_per_query", {}).items():
        for n, us in by_n.items():
            lines.append(
                f"{name} PIROMEnsemble.predict on arrays (input checks, fused float64 pass) N={n}: {us:.3f} us/query"
            )
    for name, e in result.get("float32_error", {}).items():
        lines.append(f"{name} float32 vs float64: max |dCL| {e['max_abs_cl']:.1e}, max |dCD|/CD {e['max_rel_cd']:.1e}")
    return lines


def plot(rows: list[dict], path: Path) -> None:
    """Queries/s against batch size (log-log), one panel per dtype, one colour per variant: the batch kernel
    (solid), its roofline (dotted) and torch on CPU (faint, dashed); NeuralFoil xlarge and the target on both."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    dtypes = [d for d in ("float64", "float32") if any(r["dtype"] == d for r in rows)]
    fig = Figure(figsize=(11, 5.8), layout="constrained")
    axes = fig.subplots(1, len(dtypes), sharey=True, squeeze=False)[0]
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    colours = {v: matplotlib.colormaps["tab10"](i % 10) for i, v in enumerate(variants)}
    nf = sorted(
        {r["batch"]: r["neuralfoil_us_per_query"] for r in rows if not math.isnan(r["neuralfoil_us_per_query"])}.items()
    )
    for ax, dtype in zip(axes, dtypes):
        for variant in variants:
            rs = sorted((r for r in rows if r["variant"] == variant and r["dtype"] == dtype), key=lambda r: r["batch"])
            if not rs:
                continue
            n, c = [r["batch"] for r in rs], colours[variant]
            ax.plot(n, [r["queries_per_s"] for r in rs], "-", marker="o", color=c)
            ax.plot(n, [1e6 / r["roofline_us"] for r in rs], ":", color=c, alpha=0.8)
            ax.plot(n, [1e6 / r["torch_us_per_query"] for r in rs], "--", marker="x", color=c, alpha=0.35)
        if nf:
            ax.plot([k for k, _ in nf], [1e6 / v for _, v in nf], "-", marker="s", color="black")
        ax.axhline(1e6 / BATCH_TARGET_US, color="grey", lw=0.9, ls="-.")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("batch size (queries)")
        ax.set_title(dtype)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("queries per second (wall, all cores)")
    by_variant = [Line2D([], [], color=colours[v], marker="o", label=v) for v in variants]
    by_style = [
        Line2D([], [], color="dimgrey", marker="o", label="aerorom (1 query: the single-query kernel)"),
        Line2D([], [], color="dimgrey", ls=":", label="roofline (FLOPs at the GEMM rate + tanh)"),
        Line2D([], [], color="dimgrey", ls="--", marker="x", alpha=0.5, label="same network in torch (CPU)"),
        Line2D([], [], color="black", marker="s", label="NeuralFoil xlarge"),
        Line2D([], [], color="grey", ls="-.", label=f"target {BATCH_TARGET_US} us/query"),
    ]
    fig.legend(handles=by_variant + by_style, loc="outside lower center", ncol=6, fontsize=8, frameon=False)
    fig.suptitle(f"PI-ROM batch throughput ({os.cpu_count()} cores, shared; load {os.getloadavg()[0]:.1f})")
    io.save_figure(path, fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model-dir", type=Path, action="append", help="a PIROM or ensemble folder (repeatable)")
    parser.add_argument("--ensemble", type=Path, nargs="+", default=[], help="PIROMs averaged as one seed ensemble")
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "throughput")
    parser.add_argument("--sizes", default="1,100,10000,1000000")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--budget", type=float, default=2.0, help="seconds per measurement at most (fewer repeats)")
    parser.add_argument("--torch-max", type=int, default=100_000, help="largest batch timed through torch")
    parser.add_argument("--neuralfoil-max", type=int, default=10_000, help="largest NeuralFoil batch (time, memory)")
    parser.add_argument("--deployed-max", type=int, default=10_000, help="largest batch of an ensemble's predict()")
    parser.add_argument("--threads", type=int, default=None, help="threads of the batch path (default: BLAS's)")
    parser.add_argument("--first-call", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.first_call:
        _first_call_child(args.first_call)
        return
    model_dirs = args.model_dir or [d for d in (ROOT / "models" / n for n in DEPLOYED) if d.is_dir()]
    subjects = [Subject(d.name, load_model(d), d) for d in model_dirs]
    if args.ensemble:
        ensemble = PIROMEnsemble([PIROM.load(d) for d in args.ensemble])
        subjects.append(Subject(f"ensemble-{len(args.ensemble)}", ensemble))
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    load_before = os.getloadavg()
    t_start = time.perf_counter()
    print(
        f"{os.cpu_count()} cores, load average {load_before[0]:.2f} (shared machine: best of {args.repeats}); "
        f"NumPy {np.__version__}, batch threads {fw.default_threads() if args.threads is None else args.threads}; "
        f"subjects {', '.join(f'{s.name} (ensemble of {len(s.roms)})' if s.ensemble else s.name for s in subjects)}"
    )
    result = measure(subjects, sizes, args)
    for subject in subjects:
        if subject.folder is not None:
            result["single"][subject.name]["first_call"] = first_call(subject.folder)
    result["float32_error"] = float32_error(subjects)
    result["machine"] = {
        "cores": os.cpu_count(),
        "load_before": load_before,
        "load_after": os.getloadavg(),
        "numpy": np.__version__,
        "batch_threads": fw.default_threads(),
        "ensembles": [str(s.folder) for s in subjects if s.folder is not None and is_ensemble(s.folder)],
        "run_s": time.perf_counter() - t_start,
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

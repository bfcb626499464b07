"""Training of the PI-ROM: least-squares physics fit, then Adam on the standardised residuals (MSE).

Model selection uses the validation split only (``ModelConfig.selection``: best, smoothed or fixed-length); the test
split is never seen.
"""

from __future__ import annotations

import contextlib
import copy
import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from typing import Any

import numpy as np
import pandas as pd
import torch
from tqdm.auto import tqdm

from aerorom.data.tables import REQUIRED_COLUMNS, check_table
from aerorom.rom.baseline import PhysicsBaseline
from aerorom.rom.config import ModelConfig, as_model_config
from aerorom.rom.ensemble import PIROMEnsemble
from aerorom.rom.features import (
    apply_residuals,
    branch_columns,
    build_features,
    feature_names,
    fit_scalers,
    residual_targets,
)
from aerorom.rom.metrics import coefficient_metrics, objective
from aerorom.rom.network import ResidualNetwork
from aerorom.rom.pirom import PIROM
from aerorom.rom.query import inside


def envelope_of(df: pd.DataFrame) -> dict[str, tuple[float, float]]:
    return {k: (float(df[k].min()), float(df[k].max())) for k in ("alpha_deg", "camber", "re")}


class _Prepared:
    """Standardised tensors of one split for the network (features, residual targets)."""

    def __init__(self, df: pd.DataFrame, physics: PhysicsBaseline, cfg: ModelConfig, names: list[str]):
        a, c, r = (df[k].to_numpy(float) for k in ("alpha_deg", "camber", "re"))
        self.cl_phys, self.cd_phys = physics.predict(a, c, r)
        self.features = build_features(names, a, c, r, self.cl_phys)
        self.residuals = residual_targets(df["cl"], df["cd"], self.cl_phys, self.cd_phys, cfg.positive_drag)

    def standardised(self, scalers: dict) -> torch.Tensor:
        return torch.from_numpy(
            (self.features - np.asarray(scalers["feature_mean"])) / np.asarray(scalers["feature_std"])
        )

    def tensors(self, scalers: dict) -> tuple[torch.Tensor, torch.Tensor]:
        y = (self.residuals - np.asarray(scalers["target_mean"])) / np.asarray(scalers["target_std"])
        return self.standardised(scalers), torch.from_numpy(y)


# The smoothness penalty aims under the continuity check's bounds by this factor, so a model that meets the
# penalty passes the check with room (the check's grid points are not the training rows).
LIFT_SLOPE_MARGIN = 0.8


class LiftSlopePenalty:
    """Mean over probe points and axes of ``(max(|dCL| - bound, 0) / bound)^2``: ``dCL`` the model's CL change from
    a probe to its neighbour one continuity-grid step along alpha, camber or Re (``evaluation.continuity_steps`` of
    the envelope), ``bound`` = ``LIFT_SLOPE_MARGIN`` x ``evaluation.CONTINUITY_BOUNDS`` of that axis.

    The probes are ``n`` points drawn uniformly (seeded) over the envelope in alpha, camber and ln Re, not the
    training rows: probed only at the rows, the penalty flattens CL next to each row and pushes an unresolved drop
    into the gap between rows, steeper than before. Zero wherever CL is no steeper than the bound, so the fit is
    untouched there; it acts on cliffs only. The probes' and neighbours' standardised features and the physics CL
    change are computed once; a call evaluates the lift branch at the probes ``idx`` and their three neighbours.
    """

    def __init__(self, envelope: dict, physics: PhysicsBaseline, names: list[str], scalers: dict, n: int, seed: int):
        from aerorom.rom.evaluation import CONTINUITY_BOUNDS, continuity_steps

        rng = np.random.default_rng(seed)
        (a0, a1), (c0, c1), (r0, r1) = (envelope[k] for k in ("alpha_deg", "camber", "re"))
        a, c = rng.uniform(a0, a1, n), rng.uniform(c0, c1, n)
        r = np.exp(rng.uniform(np.log(r0), np.log(r1), n))
        steps = continuity_steps(envelope)
        mean, std = np.asarray(scalers["feature_mean"]), np.asarray(scalers["feature_std"])

        def standardised(a, c, r, cl_phys):
            return torch.from_numpy((build_features(names, a, c, r, cl_phys) - mean) / std)

        base = physics.predict_cl(a, c)
        self.probes = standardised(a, c, r, base)  # (N, F)
        shifted = {
            "alpha_deg": (a + steps["alpha_deg"], c, r),
            "camber": (a, c + steps["camber"], r),
            "re": (a, c, r * steps["re"]),
        }
        feats, d_phys = [], []
        for name in CONTINUITY_BOUNDS:
            a2, c2, r2 = shifted[name]
            cl2 = physics.predict_cl(a2, c2)
            feats.append(standardised(a2, c2, r2, cl2))
            d_phys.append(torch.from_numpy(cl2 - base))
        self.features = torch.stack(feats)  # (3, N, F)
        self.d_phys = torch.stack(d_phys).unsqueeze(-1)  # (3, N, 1)
        bounds = [LIFT_SLOPE_MARGIN * b for b in CONTINUITY_BOUNDS.values()]
        self.bounds = torch.tensor(bounds, dtype=torch.float64).view(3, 1, 1)
        self.cl_std = float(scalers["target_std"][0])

    def __call__(self, network: ResidualNetwork, idx) -> torch.Tensor:
        r0 = network.lift_residual(self.probes[idx])
        neighbours = self.features[:, idx]
        n = neighbours.shape[1]
        r1 = network.lift_residual(neighbours.reshape(3 * n, -1)).view(3, n, 1)
        change = (r1 - r0) * self.cl_std + self.d_phys[:, idx]
        return (torch.relu(change.abs() - self.bounds) / self.bounds).square().mean()


def predict_torch(network: ResidualNetwork, rom: PIROM, alpha_deg, camber, re) -> tuple[np.ndarray, np.ndarray]:
    """Prediction through the torch modules (reference for the NumPy path; not for production use)."""
    a, c, r = (np.asarray(v, dtype=float).ravel() for v in np.broadcast_arrays(alpha_deg, camber, re))
    cl_phys, cd_phys = rom.physics.predict(a, c, r)
    s = rom.scalers
    if s is None:
        raise ValueError(f"{rom.name} has no residual network (physics only): nothing to run through torch")
    x = (build_features(s["feature_names"], a, c, r, cl_phys) - np.asarray(s["feature_mean"])) / np.asarray(
        s["feature_std"]
    )
    with torch.no_grad():
        out = network(torch.from_numpy(x)).numpy()
    res = out * np.asarray(s["target_std"]) + np.asarray(s["target_mean"])
    return apply_residuals(cl_phys, cd_phys, res, rom.positive_drag)


def build_network(cfg: ModelConfig) -> ResidualNetwork:
    lift_cols, drag_cols, re_col = branch_columns(
        feature_names(cfg.inputs, cfg.lift_input, cfg.lift_cl_phys), cfg.re_coupling, cfg.lift_cl_phys, cfg.lift_input
    )
    return ResidualNetwork(
        lift_cols, drag_cols, cfg.width, cfg.depth, cfg.activation, cfg.linear_layers, re_col
    ).double()


def fit_pirom(
    train_df: pd.DataFrame, val_df: pd.DataFrame | None, model_cfg: Any, seed: int, progress: bool = True
) -> tuple[PIROM, pd.DataFrame]:
    """Fit the physics baseline and the residual network; returns the model and the per-check history.

    The network state kept is the one ``selection`` picks on validation. With ``refit_with_val`` the model is then
    retrained from the same seed on train+val for exactly the selected number of epochs (more Reynolds numbers per
    airfoil to extrapolate from); its ``val_*`` metrics stay those of the held-out fit, so they remain honest.
    """
    cfg = as_model_config(model_cfg)
    train_df = check_table(train_df, "train data", REQUIRED_COLUMNS)
    val_df = check_table(val_df, "val data", REQUIRED_COLUMNS) if val_df is not None and len(val_df) else None
    rom, history = _fit_once(train_df, val_df, cfg, seed, progress)
    metrics = split_metrics(rom, train_df, "train")
    if val_df is not None:
        metrics.update(split_metrics(rom, val_df, "val"))
        metrics["val_objective"] = objective(metrics, "val")
        best_epoch = selected_epoch(history)
        if len(history):
            metrics["best_epoch"] = float(best_epoch)
            metrics["min_val_loss_epoch"] = float(history.loc[history["val_loss"].idxmin(), "epoch"])
        if cfg.refit_with_val:
            full = pd.concat([train_df, val_df], ignore_index=True)
            rom, _ = _fit_once(full, None, cfg, seed, progress, stop_epoch=best_epoch)
            metrics.update(split_metrics(rom, full, "refit"))
            metrics["refit_epochs"] = float(best_epoch)
    rom.metrics = metrics
    return rom, history


def fit_ensemble(
    train_df: pd.DataFrame, val_df: pd.DataFrame | None, model_cfg: Any, seed: int, progress: bool = True
) -> tuple[PIROMEnsemble, pd.DataFrame]:
    """``model.ensemble_size`` PI-ROMs from seeds ``seed, seed+1, ...`` (each exactly as :func:`fit_pirom`), averaged.

    Metrics: the ensemble's own train/val metrics and objective, plus ``member_mean_val_objective`` and
    ``member_std_val_objective``; with ``refit_with_val`` the members saw val, so the ``val_*`` figures are the
    members' held-out fits' (mean over seeds) and the ensemble's own are ``refit_*`` (train+val). The history is the
    first member's.
    """
    cfg = as_model_config(model_cfg)
    seeds = [seed + k for k in range(cfg.ensemble_size)]
    workers = cfg.ensemble_workers or (os.cpu_count() or 1)
    workers = max(1, min(workers, len(seeds)))
    if workers == 1:
        fits = [fit_pirom(train_df, val_df, cfg, seed=s, progress=progress) for s in seeds]
    else:
        # one process per member (each trains on one thread, see one_torch_thread): spawned, so no worker inherits
        # the parent's torch/OpenMP state; results come back in seed order
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = [pool.submit(fit_pirom, train_df, val_df, cfg, s, False) for s in seeds]
            done = tqdm(
                as_completed(futures), total=len(futures), desc=f"train {cfg.name} members", disable=not progress
            )
            for _ in done:
                pass
            fits = [f.result() for f in futures]
    members = [rom for rom, _ in fits]
    history = fits[0][1]
    ensemble = PIROMEnsemble(members, seeds)
    metrics = split_metrics(ensemble, train_df, "train")
    if val_df is not None and len(val_df):
        member_objectives = np.array([m.metrics["val_objective"] for m in members])
        metrics["member_mean_val_objective"] = float(member_objectives.mean())
        metrics["member_std_val_objective"] = float(member_objectives.std(ddof=1)) if len(members) > 1 else 0.0
        if cfg.refit_with_val:
            # the members were refitted on train+val: the honest val figures are the held-out fits' (mean over seeds)
            for key in members[0].metrics:
                if key.startswith("val_"):
                    metrics[key] = float(np.mean([m.metrics[key] for m in members]))
            metrics.update(split_metrics(ensemble, pd.concat([train_df, val_df], ignore_index=True), "refit"))
        else:
            metrics.update(split_metrics(ensemble, val_df, "val"))
            metrics["val_objective"] = objective(metrics, "val")
        for key in ("best_epoch", "refit_epochs"):
            if key in members[0].metrics:
                metrics[key] = members[0].metrics[key]
    metrics["ensemble_size"] = float(len(members))
    ensemble.metrics = metrics
    return ensemble, history


def distill_pirom(
    teacher: PIROM | PIROMEnsemble,
    train_df: pd.DataFrame,
    val_df: pd.DataFrame | None,
    model_cfg: Any,
    seed: int,
    progress: bool = True,
) -> tuple[PIROM, pd.DataFrame]:
    """One PI-ROM fitted to ``teacher``'s answers (``model.teacher``): knowledge distillation.

    The rows are the teacher's (CL, CD) at every data point (train + val) inside its envelope plus at
    ``model.distill_points`` points drawn uniformly (seeded) over that envelope in alpha, camber and ln Re: between
    and around the polars, where the data say nothing and the teacher's averaged answer is what is deployed. The
    student keeps the teacher's physics baseline and envelope, so only the residual network is new.

    Metrics: ``train_*`` / ``refit_*`` against the data (train; train + val); ``val_*`` and ``val_objective``
    are the teacher's held-out figures when it has them (the student saw the teacher's answers at the val points,
    so its own val figures would not be held out); ``distill_gap_*``: the student against the teacher on its rows.
    """
    cfg = as_model_config(model_cfg)
    physics = teacher.physics  # an ensemble's is None if its members' baselines differ: then one is fitted below
    train_df = check_table(train_df, "train data", REQUIRED_COLUMNS)
    val_df = check_table(val_df, "val data", REQUIRED_COLUMNS) if val_df is not None and len(val_df) else None
    seen = pd.concat([train_df, val_df], ignore_index=True) if val_df is not None else train_df
    a, c, r = (seen[k].to_numpy(float) for k in ("alpha_deg", "camber", "re"))
    keep = inside(teacher.envelope, a, c, r)
    rng = np.random.default_rng(seed)
    (a0, a1), (c0, c1), (r0, r1) = (teacher.envelope[k] for k in ("alpha_deg", "camber", "re"))
    n = cfg.distill_points
    rows = pd.DataFrame(
        {
            "alpha_deg": np.concatenate([a[keep], rng.uniform(a0, a1, n)]),
            "camber": np.concatenate([c[keep], rng.uniform(c0, c1, n)]),
            "re": np.concatenate([r[keep], np.exp(rng.uniform(np.log(r0), np.log(r1), n))]),
        }
    )
    rows["cl"], rows["cd"] = teacher.predict(
        rows["alpha_deg"].to_numpy(), rows["camber"].to_numpy(), rows["re"].to_numpy(), outside="raise"
    )
    if physics is None:
        physics = PhysicsBaseline((cfg.attached_alpha_min_deg, cfg.attached_alpha_max_deg)).fit(
            seen["alpha_deg"], seen["camber"], seen["re"], seen["cl"], seen["cd"]
        )
    student, history = _fit_once(rows, None, cfg, seed, progress, physics=physics, envelope=dict(teacher.envelope))
    metrics = split_metrics(student, train_df, "train")
    cl, cd = student.predict(rows["alpha_deg"].to_numpy(), rows["camber"].to_numpy(), rows["re"].to_numpy())
    gap_cl, gap_cd = np.abs(cl - rows["cl"].to_numpy()), np.abs(cd - rows["cd"].to_numpy())
    metrics.update(
        distill_rows=float(len(rows)),
        distill_gap_cl_mae=float(gap_cl.mean()),
        distill_gap_cd_mae=float(gap_cd.mean()),
        distill_gap_cl_max_abs=float(gap_cl.max()),
        distill_gap_cd_max_abs=float(gap_cd.max()),
    )
    if val_df is not None:
        metrics.update(split_metrics(student, seen, "refit"))
        held_out = {k: v for k, v in teacher.metrics.items() if k.startswith(("val_", "member_"))}
        if "val_objective" in held_out:
            metrics.update(held_out)
        else:
            metrics.update(split_metrics(student, val_df, "val"))
            metrics["val_objective"] = objective(metrics, "val")
    student.metrics = metrics
    return student, history


def _fit_once(
    train_df: pd.DataFrame,
    val_df: pd.DataFrame | None,
    cfg: ModelConfig,
    seed: int,
    progress: bool,
    stop_epoch: int | None = None,
    physics: PhysicsBaseline | None = None,
    envelope: dict | None = None,
) -> tuple[PIROM, pd.DataFrame]:
    """One fit on ``train_df``; ``physics`` and ``envelope`` (default: fitted to / the box of ``train_df``) are
    given when the rows are not measurements (distillation: the teacher's baseline and envelope)."""
    if physics is None:
        physics = PhysicsBaseline((cfg.attached_alpha_min_deg, cfg.attached_alpha_max_deg)).fit(
            train_df["alpha_deg"], train_df["camber"], train_df["re"], train_df["cl"], train_df["cd"]
        )
    envelope, config = envelope or envelope_of(train_df), asdict(cfg)
    if not cfg.residual:
        return PIROM(config, physics, envelope), pd.DataFrame(columns=["epoch", "lr", "train_loss", "val_loss"])
    torch.manual_seed(seed)
    generator = torch.Generator().manual_seed(seed)
    names = feature_names(cfg.inputs, cfg.lift_input, cfg.lift_cl_phys)
    train = _Prepared(train_df, physics, cfg, names)
    scalers = fit_scalers(train.features, train.residuals, names)
    x_train, y_train = train.tensors(scalers)
    x_val, y_val = _Prepared(val_df, physics, cfg, names).tensors(scalers) if val_df is not None else (None, None)
    network = build_network(cfg)
    slope = None
    if cfg.lift_slope_weight:  # one probe per training row, so each step's rows idx pick a random set of probes
        slope = LiftSlopePenalty(envelope, physics, names, scalers, len(train_df), seed)
    with one_torch_thread():
        history = _train_network(network, cfg, x_train, y_train, x_val, y_val, generator, progress, stop_epoch, slope)
    state = {k: v.detach().numpy().copy() for k, v in network.state_dict().items()}
    return PIROM(config, physics, envelope, scalers=scalers, state=state), history


@contextlib.contextmanager
def one_torch_thread() -> Iterator[None]:
    """Train on one intra-op thread, then restore the caller's setting.

    These networks are <= 128 wide on a few thousand rows: each product is microseconds of work, and splitting it
    across cores costs more than it saves. Measured here (2 cores, a wing member, 600 epochs): the whole training
    run 34 s on one thread against 85 s on torch's default two, and with two trainings side by side (a two-worker
    sweep, an ensemble's members) the default threads spun against each other at ~5 s an epoch instead of 0.03 s.
    The wing member's weights were byte-identical; the full-batch paper models moved ~1e-10 relative (a reduction
    over ~1000 rows is no longer split in two). One thread is also one summation order on any machine.
    """
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def selected_epoch(history: pd.DataFrame) -> int:
    """Epoch of the kept state (the ``selected`` column of a ``_train_network`` history; 0 for no history)."""
    if not len(history):
        return 0
    if "selected" in history:
        return int(history.loc[history["selected"].astype(bool), "epoch"].iloc[0])
    return int(history.loc[history["val_loss"].idxmin(), "epoch"])


def select_check(val_loss: np.ndarray, selection: str, window: int = 5, tolerance: float = 0.02) -> int:
    """Index of the check whose state is kept (see ``ModelConfig.selection``).

    ``smoothed``: trailing mean over ``window`` checks; the first check within ``tolerance`` (relative) of the
    smoothed minimum. A flat stretch of the curve then gives one answer however the last bits fall, where the raw
    minimum of a noisy plateau can sit hundreds of epochs away on another CPU.
    """
    val_loss = np.asarray(val_loss, dtype=float)
    if selection == "fixed" or not np.isfinite(val_loss).any():
        return len(val_loss) - 1
    if selection == "best":
        return int(np.nanargmin(val_loss))
    kernel = np.ones(window)
    sums = np.convolve(val_loss, kernel)[: len(val_loss)]
    counts = np.convolve(np.ones(len(val_loss)), kernel)[: len(val_loss)]
    smooth = sums / counts
    return int(np.flatnonzero(smooth <= np.nanmin(smooth) * (1.0 + tolerance))[0])


def split_metrics(rom: PIROM | PIROMEnsemble, df: pd.DataFrame, prefix: str) -> dict[str, float]:
    a, c, r = (df[k].to_numpy(float) for k in ("alpha_deg", "camber", "re"))
    cl, cd = rom.predict(a, c, r, outside="extrapolate")  # val/test may lie beyond the fitted box by design
    return coefficient_metrics(df["cl"], df["cd"], cl, cd, prefix)


def _train_network(
    network: ResidualNetwork,
    cfg: ModelConfig,
    x_train,
    y_train,
    x_val,
    y_val,
    generator: torch.Generator,
    progress: bool,
    stop_epoch: int | None = None,
    slope: LiftSlopePenalty | None = None,
) -> pd.DataFrame:
    """Adam + cosine learning-rate decay, then ``lbfgs_steps`` L-BFGS iterations from Adam's last state; keeps
    the state ``cfg.selection`` picks over both phases (no validation or ``fixed``: the last one); the history's
    ``selected`` column marks it.

    ``stop_epoch`` ends the run early on the same schedule (used to refit for a selected number of epochs).
    ``slope``: the lift smoothness penalty, added with weight ``cfg.lift_slope_weight`` to the optimised loss
    (on the same rows as each step's data term); the history's losses are the data term alone.
    """
    weights = torch.tensor([cfg.cl_loss_weight, cfg.cd_loss_weight], dtype=torch.float64)
    weights = weights / weights.sum()

    def loss_fn(x, y):
        if cfg.loss == "huber":  # x2: the quadratic zone equals the mse loss (same weight-decay balance)
            per_point = 2.0 * torch.nn.functional.huber_loss(network(x), y, reduction="none", delta=cfg.huber_delta)
        else:
            per_point = (network(x) - y).square()
        return (weights * per_point.mean(dim=0)).sum()

    def full_loss():
        loss = loss_fn(x_train, y_train)
        if slope is not None:
            loss = loss + cfg.lift_slope_weight * slope(network, slice(None))
        return loss

    optimiser = torch.optim.Adam(network.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, T_max=cfg.epochs, eta_min=cfg.lr_final)
    n = x_train.shape[0]
    batch = n if cfg.batch_size == 0 else min(cfg.batch_size, n)
    rows: list[dict] = []
    states: list[dict] = []  # state at each check (selection needs the whole validation curve)
    total = cfg.epochs + cfg.lbfgs_steps
    last = total if stop_epoch is None else max(1, min(stop_epoch, total))
    lbfgs = None
    bar = tqdm(range(1, last + 1), desc=f"train {cfg.name}", disable=not progress, mininterval=1.0)
    for epoch in bar:
        network.train()
        if epoch <= cfg.epochs:
            order = torch.randperm(n, generator=generator) if batch < n else None
            for start in range(0, n, batch):
                idx = order[start : start + batch] if order is not None else slice(None)
                optimiser.zero_grad()
                loss = loss_fn(x_train[idx], y_train[idx])
                if slope is not None:
                    loss = loss + cfg.lift_slope_weight * slope(network, idx)
                loss.backward()
                optimiser.step()
            schedule.step()
            lr = optimiser.param_groups[0]["lr"]
        else:
            lbfgs = lbfgs or _LbfgsPhase(network, full_loss, cfg.weight_decay)
            lbfgs.step()
            lr = float("nan")
        if epoch % cfg.eval_every == 0 or epoch == last:
            network.eval()
            with torch.no_grad():
                train_loss = float(loss_fn(x_train, y_train))
                val_loss = float(loss_fn(x_val, y_val)) if x_val is not None else float("nan")
            rows.append({"epoch": epoch, "lr": lr, "train_loss": train_loss, "val_loss": val_loss})
            keep_all = x_val is not None and cfg.selection != "fixed"
            if keep_all or epoch == last:
                states.append(copy.deepcopy(network.state_dict()))
            bar.set_postfix(train=f"{train_loss:.2e}", val=f"{val_loss:.2e}", refresh=False)
    history = pd.DataFrame(rows)
    if not rows:
        return history
    if x_val is None or cfg.selection == "fixed":
        chosen, state = len(rows) - 1, states[-1]
    else:
        chosen = select_check(
            history["val_loss"].to_numpy(), cfg.selection, cfg.selection_window, cfg.selection_tolerance
        )
        state = states[chosen]
    network.load_state_dict(state)
    history["selected"] = np.arange(len(rows)) == chosen
    return history


class _LbfgsPhase:
    """Full-batch L-BFGS on the training loss + ``weight_decay/2 * |theta|^2`` (the objective Adam's coupled weight
    decay follows). The data are a few hundred points, so quasi-Newton steps fit far tighter than Adam's."""

    def __init__(self, network: ResidualNetwork, train_loss, weight_decay: float):
        self.params = [p for p in network.parameters() if p.requires_grad]
        self.train_loss, self.weight_decay = train_loss, weight_decay
        self.optimiser = torch.optim.LBFGS(
            self.params,
            lr=1.0,
            max_iter=1,
            # torch's default max_eval (max_iter * 5 // 4 = 1) leaves the line search no evaluation: a first trial
            # step that overshoots is then rejected with t = 0 and every later step repeats it (the phase did
            # nothing). 25 evaluations per step, torch's own max_ls.
            max_eval=25,
            history_size=50,
            tolerance_grad=1e-12,
            tolerance_change=1e-15,
            line_search_fn="strong_wolfe",
        )

    def _closure(self):
        self.optimiser.zero_grad()
        loss = self.train_loss()
        if self.weight_decay:
            loss = loss + 0.5 * self.weight_decay * sum(p.square().sum() for p in self.params)
        loss.backward()
        return loss

    def step(self) -> None:
        self.optimiser.step(self._closure)

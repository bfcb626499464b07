"""Training of the PI-ROM: least-squares physics fit, then the residual network on the standardised residuals
(``ModelConfig.loss``: mse or huber; Adam with cosine decay, then optionally L-BFGS).

The members of a seed ensemble train side by side as one stacked network (``network.StackedNetworks``), each with
its own initial weights and mini-batch order, so each ends where it would alone. Model selection uses the
validation split only (``ModelConfig.selection``: best, smoothed or fixed-length); the test split is never seen.
"""

from __future__ import annotations

import contextlib
import copy
import multiprocessing
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, replace
from typing import Any

import numpy as np
import pandas as pd
import torch
from tqdm.auto import tqdm

from aerorom.data.tables import COEFFICIENT_COLUMNS, FLAP_COLUMN, check_table, query_columns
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
from aerorom.rom.network import ResidualNetwork, StackedNetworks
from aerorom.rom.pirom import PIROM
from aerorom.rom.query import envelope_of


def _features(
    df: pd.DataFrame, physics: PhysicsBaseline, cfg: ModelConfig, names: list[str]
) -> tuple[np.ndarray, np.ndarray]:
    """(features, residual targets) of one split's rows, before standardisation."""
    a, c, r = (df[k].to_numpy(float) for k in query_columns(df))
    cl_phys, cd_phys = physics.predict(a, c, r)
    targets = residual_targets(df["cl"], df["cd"], cl_phys, cd_phys, cfg.positive_drag)
    return build_features(names, a, c, r, cl_phys), targets


def _tensors(features: np.ndarray, targets: np.ndarray, scalers: dict) -> tuple[torch.Tensor, torch.Tensor]:
    x = (features - np.asarray(scalers["feature_mean"])) / np.asarray(scalers["feature_std"])
    y = (targets - np.asarray(scalers["target_mean"])) / np.asarray(scalers["target_std"])
    return torch.from_numpy(x), torch.from_numpy(y)


def predict_torch(network: ResidualNetwork, rom: PIROM, alpha_deg, camber, re) -> tuple[np.ndarray, np.ndarray]:
    """Prediction through the torch modules (reference for the NumPy path; not for production use)."""
    a, c, r = (np.asarray(v, dtype=float).ravel() for v in np.broadcast_arrays(alpha_deg, camber, re))
    cl_phys, cd_phys = rom.physics.predict(a, c, r)
    s = rom.scalers
    if s is None:
        raise ValueError(f"{rom.name} has no residual network (physics only): nothing to run through torch")
    features = build_features(s["feature_names"], a, c, r, cl_phys)
    x = (features - np.asarray(s["feature_mean"])) / np.asarray(s["feature_std"])
    with torch.no_grad():
        out = network(torch.from_numpy(x)).numpy()
    res = out * np.asarray(s["target_std"]) + np.asarray(s["target_mean"])
    return apply_residuals(cl_phys, cd_phys, res, rom.positive_drag)


def build_network(cfg: ModelConfig) -> ResidualNetwork:
    names = feature_names(cfg.inputs, cfg.lift_input, cfg.lift_cl_phys)
    lift, drag, re_col = branch_columns(names, cfg.re_coupling, cfg.lift_cl_phys, cfg.lift_input)
    return ResidualNetwork(lift, drag, cfg.width, cfg.depth, cfg.activation, cfg.linear_layers, re_col).double()


def fit_pirom(
    train_df: pd.DataFrame,
    val_df: pd.DataFrame | None,
    model_cfg: Any,
    seed: int,
    progress: bool = True,
    hinge_x: float | None = None,
) -> tuple[PIROM, pd.DataFrame]:
    """Fit the physics baseline and the residual network; returns the model and the per-check history.

    The network state kept is the one ``selection`` picks on validation. With ``refit_with_val`` the model is then
    retrained from the same seed on train+val for exactly the selected number of epochs (more Reynolds numbers per
    airfoil to extrapolate from); its ``val_*`` metrics stay those of the held-out fit, so they remain honest.
    A flapped section's tables (a ``flap_deg`` column) need the flap's ``hinge_x`` [x/c] (the baseline's flap theory).
    """
    return _fit_seeds(*_checked(train_df, val_df, model_cfg, hinge_x), [seed], hinge_x, progress)[0]


def _checked(
    train_df: pd.DataFrame, val_df: pd.DataFrame | None, model_cfg: Any, hinge_x: float | None
) -> tuple[pd.DataFrame, pd.DataFrame | None, ModelConfig]:
    """The tables without outliers (checked; an empty val is None) and the model config as a schema, which must
    name the tables' shape input (a ValueError says which), with ``hinge_x`` given for a flapped section."""
    cfg = as_model_config(model_cfg)
    required = (*query_columns(train_df), *COEFFICIENT_COLUMNS)
    flapped = FLAP_COLUMN in train_df.columns
    other = "camber" if flapped else FLAP_COLUMN
    if other in cfg.inputs:
        data = "a flapped section's (flap_deg)" if flapped else "a NACA family's (camber)"
        raise ValueError(f"model.inputs {cfg.inputs} name {other}, but the training data are {data}")
    if flapped != (hinge_x is not None):
        raise ValueError(
            "a flapped section's tables need the flap hinge_x (dataset.coordinate_section.hinge_x)"
            if flapped
            else "hinge_x is only for a flapped section's tables (a flap_deg column)"
        )
    train_df = check_table(train_df, "train data", required)
    val_df = check_table(val_df, "val data", required) if val_df is not None and len(val_df) else None
    return train_df, val_df, cfg


def _fit_seeds(
    train_df: pd.DataFrame, val_df: pd.DataFrame | None, cfg: ModelConfig, seeds: list[int], hinge_x, progress: bool
) -> list[tuple[PIROM, pd.DataFrame]]:
    """:func:`fit_pirom` for each seed, the members trained side by side (checked tables)."""
    roms, histories = _fit_members(train_df, val_df, cfg, seeds, progress, hinge_x=hinge_x)
    for rom in roms:
        rom.metrics = split_metrics(rom, train_df, "train")
    if val_df is None:
        return list(zip(roms, histories))
    # the epoch of each kept state (the history's ``selected`` row)
    epochs = [int(h.loc[h["selected"], "epoch"].iloc[0]) if len(h) else 0 for h in histories]
    for rom, history, best_epoch in zip(roms, histories, epochs):
        rom.metrics.update(split_metrics(rom, val_df, "val"))
        rom.metrics["val_objective"] = objective(rom.metrics, "val")
        if len(history):
            rom.metrics["best_epoch"] = float(best_epoch)
            rom.metrics["min_val_loss_epoch"] = float(history.loc[history["val_loss"].idxmin(), "epoch"])
    if cfg.refit_with_val:
        full = pd.concat([train_df, val_df], ignore_index=True)
        refits, _ = _fit_members(full, None, cfg, seeds, progress, stop_epochs=epochs, hinge_x=hinge_x)
        for refit, rom, best_epoch in zip(refits, roms, epochs):
            refit.metrics = {**rom.metrics, **split_metrics(refit, full, "refit"), "refit_epochs": float(best_epoch)}
        roms = refits
    return list(zip(roms, histories))


def fit_ensemble(
    train_df: pd.DataFrame,
    val_df: pd.DataFrame | None,
    model_cfg: Any,
    seed: int,
    progress: bool = True,
    hinge_x: float | None = None,
) -> tuple[PIROMEnsemble, pd.DataFrame]:
    """``model.ensemble_size`` PI-ROMs from seeds ``seed, seed+1, ...``, averaged; the schedule is fixed-length
    (``selection: fixed``), so a held-out run chooses nothing.

    With ``refit_with_val`` one member, seed ``seed``, is fitted on train and scored on val, as a sweep trial is:
    its ``val_*`` figures score the configuration (held out), and every member trains once on train + val (the
    ensemble's ``refit_*`` figures). Without, the members train on train and the ensemble itself is scored on val.
    The history is the held-out member's, or the first member's. ``hinge_x``: as :func:`fit_pirom`.
    """
    train_df, val_df, cfg = _checked(train_df, val_df, model_cfg, hinge_x)
    seeds = [seed + k for k in range(cfg.ensemble_size)]
    held_out = val_df is not None and cfg.refit_with_val
    rows = pd.concat([train_df, val_df], ignore_index=True) if held_out else train_df
    member_cfg = replace(cfg, refit_with_val=False)
    # members train in stacked pairs whatever the number of workers: a pair's float32 rounding differs from a
    # member's alone, so the tasks, not the machine's cores, fix the weights
    tasks: list[_Task] = [(train_df, val_df, member_cfg, [seed], hinge_x)] if held_out else []  # first: the shortest
    for i in range(0, len(seeds), STACKED_MEMBERS):
        tasks.append((rows, None if held_out else val_df, member_cfg, seeds[i : i + STACKED_MEMBERS], hinge_x))
    # 0: a process per task, even beyond the cores: the held-out member takes about half a pair's time, so with one
    # a core the second pair waited for it while a core idled (the wing's fit: 193 s so, 159 s with three processes)
    workers = min(cfg.ensemble_workers or len(tasks), len(tasks))
    results = _run_tasks(tasks, workers, f"train {cfg.name} members", progress)
    members = [rom for group in results[held_out:] for rom, _ in group]
    for member in members:  # its saved config says what it was trained on
        member.config["refit_with_val"] = cfg.refit_with_val
    ensemble = PIROMEnsemble(members, seeds)
    metrics = split_metrics(ensemble, train_df, "train")
    if held_out:
        metrics.update({k: v for k, v in results[0][0][0].metrics.items() if k.startswith("val_")})
        metrics.update(split_metrics(ensemble, rows, "refit"))
    elif val_df is not None:
        metrics.update(split_metrics(ensemble, val_df, "val"))
        metrics["val_objective"] = objective(metrics, "val")
    ensemble.metrics = {**metrics, "ensemble_size": float(len(members))}
    return ensemble, results[0][0][1]


#: Members of an ensemble trained as one stacked network (one task of :func:`_run_tasks`).
STACKED_MEMBERS = 2
_Task = tuple[pd.DataFrame, "pd.DataFrame | None", ModelConfig, list[int], "float | None"]


def _run_tasks(tasks: list[_Task], workers: int, desc: str, progress: bool) -> list[list[tuple[PIROM, pd.DataFrame]]]:
    """:func:`_fit_seeds` of each task, in order; with ``workers`` > 1 in that many spawned processes (no worker
    inherits the parent's torch/OpenMP state)."""
    if workers == 1:
        return [_fit_seeds(*task, progress) for task in tasks]
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = [pool.submit(_fit_seeds, *task, False) for task in tasks]
        for _ in tqdm(as_completed(futures), total=len(futures), desc=desc, disable=not progress):
            pass
        return [f.result() for f in futures]


def _fit_members(
    train_df: pd.DataFrame,
    val_df: pd.DataFrame | None,
    cfg: ModelConfig,
    seeds: list[int],
    progress: bool,
    stop_epochs: list[int] | None = None,
    hinge_x: float | None = None,
) -> tuple[list[PIROM], list[pd.DataFrame]]:
    """One fit per seed on ``train_df``, the networks trained side by side (:func:`_train_members`) from their own
    seeds; the physics baseline, scalers and envelope are the rows' own, shared."""
    a, s, r = (train_df[k] for k in query_columns(train_df))
    physics = PhysicsBaseline((cfg.attached_alpha_min_deg, cfg.attached_alpha_max_deg), hinge_x).fit(
        a, s, r, train_df["cl"], train_df["cd"]
    )
    envelope, config = envelope_of(train_df), asdict(cfg)
    if not cfg.residual:
        empty = pd.DataFrame(columns=["epoch", "lr", "train_loss", "val_loss"])
        return [PIROM(config, physics, envelope) for _ in seeds], [empty.copy() for _ in seeds]
    names = feature_names(cfg.inputs, cfg.lift_input, cfg.lift_cl_phys)
    features, targets = _features(train_df, physics, cfg, names)
    scalers = fit_scalers(features, targets, names)
    x_train, y_train = _weighted(*_tensors(features, targets, scalers), train_df, cfg)
    x_val = y_val = None
    if val_df is not None:
        x_val, y_val = _weighted(*_tensors(*_features(val_df, physics, cfg, names), scalers), val_df, cfg)
    networks = []
    for seed in seeds:
        torch.manual_seed(seed)
        networks.append(build_network(cfg))
    generators = [torch.Generator().manual_seed(seed) for seed in seeds]
    with one_torch_thread():
        histories = _train_members(networks, cfg, x_train, y_train, x_val, y_val, generators, progress, stop_epochs)
    roms = []
    for network in networks:
        state = {k: v.detach().numpy().copy() for k, v in network.state_dict().items()}
        roms.append(PIROM(config, physics, envelope, scalers=copy.deepcopy(scalers), state=state))
    return roms, histories


@contextlib.contextmanager
def one_torch_thread() -> Iterator[None]:
    """Train on one intra-op thread, then restore the caller's setting: these networks are <= 128 wide on a few
    thousand rows, so splitting a product across cores costs more than it saves (and two trainings side by side
    spin against each other); one thread is also one summation order on any machine."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def _smoothed(val_loss: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over ``window`` checks (fewer at the start)."""
    kernel = np.ones(window)
    sums = np.convolve(val_loss, kernel)[: len(val_loss)]
    return sums / np.convolve(np.ones(len(val_loss)), kernel)[: len(val_loss)]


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
    smooth = _smoothed(val_loss, window)
    return int(np.flatnonzero(smooth <= np.nanmin(smooth) * (1.0 + tolerance))[0])


def split_metrics(rom: PIROM | PIROMEnsemble, df: pd.DataFrame, prefix: str) -> dict[str, float]:
    a, c, r = (df[k].to_numpy(float) for k in query_columns(df))
    cl, cd = rom.predict(a, c, r, outside="extrapolate")  # val/test may lie beyond the fitted box by design
    return coefficient_metrics(df["cl"], df["cd"], cl, cd, prefix)


def _weighted(
    x: torch.Tensor, y: torch.Tensor, df: pd.DataFrame, cfg: ModelConfig
) -> tuple[torch.Tensor, torch.Tensor]:
    """With ``cfg.separated_weight`` != 1, each row's weight in the loss as a third column of the targets (so a
    mini-batch's rows carry theirs): ``separated_weight`` below ``separated_below_deg``, else 1."""
    if cfg.separated_weight == 1.0:
        return x, y
    below = torch.from_numpy(df["alpha_deg"].to_numpy(float) < cfg.separated_below_deg)
    w = torch.where(below, cfg.separated_weight, 1.0).to(y.dtype)
    return x, torch.cat([y, w[:, None]], dim=1)


def _train_members(
    networks: list[ResidualNetwork],
    cfg: ModelConfig,
    x_train: torch.Tensor,
    y_train: torch.Tensor,
    x_val: torch.Tensor | None,
    y_val: torch.Tensor | None,
    generators: list[torch.Generator],
    progress: bool,
    stop_epochs: list[int] | None = None,
) -> list[pd.DataFrame]:
    """Adam + cosine learning-rate decay on all members at once (:class:`StackedNetworks`, in ``cfg.dtype``), then
    per member up to ``lbfgs_steps`` full-batch L-BFGS iterations (``cfg.lbfgs_dtype``, ending early once
    ``lbfgs_tolerance`` says it has converged). Keeps per member the state ``cfg.selection`` picks over both phases
    (no validation or ``fixed``: the last one); each history's ``selected`` column marks it. ``stop_epochs`` ends
    each member early on the same schedule (a refit for a selected number of epochs).

    The members' losses are summed, so each member's gradient is its own; Adam is element-wise and each member
    draws its mini-batch order from its own generator, so each follows the trajectory it would follow alone.
    """
    size, total = len(networks), cfg.epochs + cfg.lbfgs_steps
    lasts = [total if stop_epochs is None else max(1, min(e, total)) for e in stop_epochs or [total] * size]
    weights = torch.tensor([cfg.cl_loss_weight, cfg.cd_loss_weight], dtype=torch.float64)
    weights = weights / weights.sum()

    def member_loss(out: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """Weighted mean over rows per member: (..., N, 2) -> (...); targets with a third column (``_weighted``)
        weigh each row by it."""
        row_weights = y[..., 2:] if y.shape[-1] == 3 else None
        y = y[..., :2]
        if cfg.loss == "huber":  # x2: the quadratic zone equals the mse loss (same weight-decay balance)
            per_point = 2.0 * torch.nn.functional.huber_loss(out, y, reduction="none", delta=cfg.huber_delta)
        else:
            per_point = (out - y).square()
        if row_weights is None:
            per_row = per_point.mean(dim=-2)
        else:
            per_row = (per_point * row_weights).sum(dim=-2) / row_weights.sum(dim=-2)
        return (per_row * weights.to(out.dtype)).sum(dim=-1)

    keep_all = x_val is not None and cfg.selection != "fixed"
    rows: list[list[dict]] = [[] for _ in networks]
    states: list[list[dict]] = [[] for _ in networks]  # state at each check (selection needs the whole curve)

    def record(e: int, epoch: int, lr: float, train_loss: float, val_loss: float) -> None:
        rows[e].append({"epoch": epoch, "lr": lr, "train_loss": train_loss, "val_loss": val_loss})
        if keep_all and cfg.patience and epoch < lasts[e]:
            curve = np.array([row["val_loss"] for row in rows[e]])  # the curve the selection reads: raw or smoothed
            if cfg.selection != "best":
                curve = _smoothed(curve, cfg.selection_window)
            if epoch - rows[e][int(np.nanargmin(curve))]["epoch"] >= cfg.patience:
                lasts[e] = epoch  # stalled: the selection sees the curve up to here
        if keep_all or epoch == lasts[e]:
            states[e].append(copy.deepcopy(networks[e].state_dict()))

    # phase 1: Adam on the stacked members
    dtype = getattr(torch, cfg.dtype)
    stack = StackedNetworks(networks).to(dtype)
    xs, ys = x_train.to(dtype), y_train.to(dtype)
    n = xs.shape[0]
    x_all, y_all = xs.expand(size, *xs.shape), ys.expand(size, *ys.shape)
    xv = yv = None
    if x_val is not None and y_val is not None:
        xv, yv = x_val.to(dtype).expand(size, *x_val.shape), y_val.to(dtype).expand(size, *y_val.shape)
    # fused: one kernel a step for every parameter (at these sizes a fifth less CPU a step than foreach; the
    # paper variants' float64 fits end within 1e-8 of foreach's, the float32 wing phase within its rounding)
    optimiser = torch.optim.Adam(stack.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, T_max=cfg.epochs, eta_min=cfg.lr_final)
    batch = n if cfg.batch_size == 0 else min(cfg.batch_size, n)
    adam_last = min(cfg.epochs, max(lasts))
    bar = tqdm(range(1, adam_last + 1), desc=f"train {cfg.name}", disable=not progress, mininterval=1.0)
    for epoch in bar:
        if epoch > max(lasts):
            break
        orders = torch.stack([torch.randperm(n, generator=g) for g in generators]) if batch < n else None
        for start in range(0, n, batch):
            optimiser.zero_grad()
            if orders is None:
                loss = member_loss(stack(x_all), y_all)
            else:
                idx = orders[:, start : start + batch]
                loss = member_loss(stack(xs[idx]), ys[idx])
            loss.sum().backward()
            optimiser.step()
        schedule.step()
        due = [e for e in range(size) if epoch <= lasts[e] and (epoch % cfg.eval_every == 0 or epoch == lasts[e])]
        if due:
            with torch.no_grad():
                train_loss = member_loss(stack(x_all), y_all).tolist()
                val_loss = [float("nan")] * size
                if xv is not None and yv is not None:
                    val_loss = member_loss(stack(xv), yv).tolist()
            stack.write_to(networks)
            lr = optimiser.param_groups[0]["lr"]
            for e in due:
                record(e, epoch, lr, train_loss[e], val_loss[e])
            bar.set_postfix(train=f"{np.mean(train_loss):.2e}", val=f"{np.mean(val_loss):.2e}", refresh=False)
    stack.write_to(networks)

    # phase 2: L-BFGS per member, in cfg.lbfgs_dtype (the networks are float64 again afterwards)
    lbfgs_dtype = getattr(torch, cfg.lbfgs_dtype)
    xl, yl = x_train.to(lbfgs_dtype), y_train.to(lbfgs_dtype)
    xlv, ylv = (
        (x_val.to(lbfgs_dtype), y_val.to(lbfgs_dtype)) if x_val is not None and y_val is not None else (None, None)
    )
    for e, network in enumerate(networks):
        if lasts[e] <= cfg.epochs:
            continue
        network.to(lbfgs_dtype)

        def full_loss(network: ResidualNetwork = network) -> torch.Tensor:
            return member_loss(network(xl), yl)

        lbfgs = _LbfgsPhase(network, full_loss, cfg.weight_decay)
        previous, epoch = float("inf"), cfg.epochs
        while epoch < lasts[e]:
            # up to the next check in one call: torch's L-BFGS evaluates the loss once more at the start of every
            # call, so one call per iteration cost twice the evaluations (the iterates are the same)
            stop = min((epoch // cfg.eval_every + 1) * cfg.eval_every, lasts[e])
            lbfgs.run(stop - epoch)
            epoch, objective_now = stop, lbfgs.objective()
            # converged: the objective fell by less than lbfgs_tolerance (relative) since the last check
            if previous - objective_now <= cfg.lbfgs_tolerance * abs(objective_now) and epoch < lasts[e]:
                lasts[e] = epoch
            previous = objective_now
            with torch.no_grad():
                train_loss_e = float(member_loss(network(xl), yl))
                val_loss_e = float("nan")
                if xlv is not None and ylv is not None:
                    val_loss_e = float(member_loss(network(xlv), ylv))
            record(e, epoch, float("nan"), train_loss_e, val_loss_e)
        network.double()

    histories = [pd.DataFrame(member_rows) for member_rows in rows]
    for network, history, member_states in zip(networks, histories, states):
        if len(history):
            chosen = len(history) - 1
            if keep_all:
                curve = history["val_loss"].to_numpy()
                chosen = select_check(curve, cfg.selection, cfg.selection_window, cfg.selection_tolerance)
            network.load_state_dict(member_states[chosen if keep_all else -1])
            history["selected"] = np.arange(len(history)) == chosen
    return histories


class _LbfgsPhase:
    """Full-batch L-BFGS on the training loss + ``weight_decay/2 * |theta|^2`` (the objective Adam's coupled weight
    decay follows). The data are a few hundred points, so quasi-Newton steps fit far tighter than Adam's."""

    def __init__(self, network: ResidualNetwork, train_loss, weight_decay: float):
        self.params = [p for p in network.parameters() if p.requires_grad]
        self.train_loss, self.weight_decay = train_loss, weight_decay
        self.optimiser = torch.optim.LBFGS(
            self.params,
            lr=1.0,
            # max_iter and max_eval are set per call (run). torch's default max_eval (max_iter * 5 // 4) left the
            # line search of one iteration no evaluation: a first trial step that overshoots was then rejected with
            # t = 0 and every later step repeated it (the phase did nothing). 25 per iteration, torch's own max_ls.
            history_size=50,
            tolerance_grad=1e-12,
            tolerance_change=1e-15,
            line_search_fn="strong_wolfe",
        )

    def _objective(self) -> torch.Tensor:
        loss = self.train_loss()
        if self.weight_decay:
            loss = loss + 0.5 * self.weight_decay * sum(p.square().sum() for p in self.params)
        return loss

    def _closure(self):
        self.optimiser.zero_grad()
        loss = self._objective()
        loss.backward()
        return loss

    def objective(self) -> float:
        """The objective at the current weights."""
        with torch.no_grad():
            return float(self._objective())

    def run(self, iterations: int) -> None:
        """``iterations`` iterations (the line searches share 25 evaluations an iteration); calls torch again for
        the rest if it ended early, until it makes no more progress."""
        state = self.optimiser.state[self.params[0]]
        group = self.optimiser.param_groups[0]
        while iterations > 0:
            before = state.get("n_iter", 0)
            group["max_iter"], group["max_eval"] = iterations, 25 * iterations
            self.optimiser.step(self._closure)
            done = state["n_iter"] - before
            if done == 0:  # converged: no step left to take
                return
            iterations -= done

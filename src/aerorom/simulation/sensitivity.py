"""How accurate must the ROM be? Laps against a decider of controlled accuracy, and the envelope survey.

:class:`DegradedAero` wraps a model (normally the plant: the XFOIL table) and answers
``CL (1 + cl_bias) + cl_noise * e_CL`` and ``CD (1 + cd_bias) + cd_noise * e_CD``, where ``e`` is a seeded, smooth,
unit-RMS random field over the (normalised) envelope: a fixed error function of the query, as a trained ROM's
error is, rather than white noise per call (which would make the controllers dither and the inversion ill-posed).
:func:`run_sensitivity` laps each case for each controller and circuit and reports the lap-time and energy change
against the perfect decider (the plant itself). :func:`envelope_survey` drives every circuit with a decider of a
given envelope and reports the share of the controller's queries outside it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from aerorom.simulation.aero import AeroModel
from aerorom.simulation.control import ControllerConfig, build_controller
from aerorom.simulation.lap import SimConfig, simulate_lap
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import Vehicle

FIELD_MODES = 12  # cosines in the random error field
FIELD_WAVENUMBER = 2.0 * math.pi  # rad per envelope width (std of the random wavenumbers): ~1 wave per envelope
# the lap metrics of run_sensitivity's rows
LAP_KEYS = tuple(
    "lap_time_s energy_propulsive_kj energy_wing_drag_kj energy_wing_drag_believed_kj belief_downforce_err_mean_n "
    "belief_drag_err_mean_n".split()
)


class DegradedAero(AeroModel):
    """A model with a known error: relative bias plus a seeded smooth random error, on CL and CD separately."""

    name = "degraded"

    def __init__(
        self,
        base: AeroModel,
        cl_bias: float = 0.0,
        cd_bias: float = 0.0,
        cl_noise: float = 0.0,
        cd_noise: float = 0.0,
        seed: int = 0,
    ):
        for key, value in (("cl_noise", cl_noise), ("cd_noise", cd_noise)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{key} must be a finite number >= 0, got {value}")
        for key, value in (("cl_bias", cl_bias), ("cd_bias", cd_bias)):
            if not (math.isfinite(value) and value > -1):
                raise ValueError(f"{key} must be a finite number > -1, got {value}")
        self.base = base
        self.envelope = dict(base.envelope)
        self.cl_bias, self.cd_bias, self.cl_noise, self.cd_noise = cl_bias, cd_bias, cl_noise, cd_noise
        rng = np.random.default_rng(seed)
        self._k = rng.normal(size=(2, FIELD_MODES, 3)) * FIELD_WAVENUMBER
        self._phase = rng.uniform(0.0, 2.0 * math.pi, size=(2, FIELD_MODES))
        e = self.envelope
        self._lo = np.array([e["alpha_deg"][0], e["camber"][0], math.log(e["re"][0])])
        span = np.array([e["alpha_deg"][1], e["camber"][1], math.log(e["re"][1])]) - self._lo
        self._span = np.where(span > 0, span, 1.0)

    def error_field(self, which: int, a, c, r) -> np.ndarray:
        """The unit-RMS random error (which: 0 CL, 1 CD) at in-envelope queries."""
        x = np.stack([np.asarray(a, float), np.asarray(c, float), np.log(np.asarray(r, float))], axis=-1)
        x = (x - self._lo) / self._span
        arg = x @ self._k[which].T + self._phase[which]
        return math.sqrt(2.0 / FIELD_MODES) * np.cos(arg).sum(axis=-1)

    def _degrade(self, cl, cd, a, c, r):
        cl = np.asarray(cl, float) * (1.0 + self.cl_bias)
        cd = np.asarray(cd, float) * (1.0 + self.cd_bias)
        if self.cl_noise:
            cl = cl + self.cl_noise * self.error_field(0, a, c, r)
        if self.cd_noise:
            cd = cd + self.cd_noise * self.error_field(1, a, c, r)
        return cl, np.maximum(cd, 1e-5)

    def _predict(self, a, c, r):
        cl, cd = self.base._predict(a, c, r)
        return self._degrade(cl, cd, a, c, r)

    def coefficients_grid(self, alphas: np.ndarray, cambers: np.ndarray, re: float):
        cl, cd = self.base.coefficients_grid(alphas, cambers, re)
        e = self.envelope
        a, c = np.meshgrid(
            np.clip(np.asarray(alphas, float), *e["alpha_deg"]),
            np.clip(np.asarray(cambers, float), *e["camber"]),
            indexing="ij",
        )
        r = np.full(a.shape, min(max(float(re), e["re"][0]), e["re"][1]))
        return self._degrade(cl, cd, a, c, r)


@dataclass(frozen=True)
class Case:
    """One decider accuracy: relative biases and smooth-noise amplitudes (absolute CL, CD units)."""

    label: str
    cl_bias: float = 0.0
    cd_bias: float = 0.0
    cl_noise: float = 0.0
    cd_noise: float = 0.0


DEFAULT_CASES = (
    Case("perfect"),
    Case("CL -20%", cl_bias=-0.2),
    Case("CL -10%", cl_bias=-0.1),
    Case("CL +10%", cl_bias=0.1),
    Case("CL +20%", cl_bias=0.2),
    Case("CD -30%", cd_bias=-0.3),
    Case("CD +30%", cd_bias=0.3),
    Case("noise CL 0.05 CD 0.002", cl_noise=0.05, cd_noise=0.002),
    Case("noise CL 0.15 CD 0.006", cl_noise=0.15, cd_noise=0.006),
)


def model_error(model: AeroModel, truth: AeroModel, box: dict[str, tuple[float, float]], n: int = 9) -> dict:
    """The model's error against the truth on an n^3 grid of a box (the actuator's range at the circuits' Re):
    RMS and max |CL error|, RMS relative CD error."""
    a, c, r = np.meshgrid(
        np.linspace(*box["alpha_deg"], n),
        np.linspace(*box["camber"], n),
        np.geomspace(*box["re"], n),
        indexing="ij",
    )
    cl_m, cd_m = model.coefficients(a, c, r)
    cl_t, cd_t = truth.coefficients(a, c, r)
    return {
        "cl_rmse": float(np.sqrt(np.mean((cl_m - cl_t) ** 2))),
        "cl_max_abs": float(np.max(np.abs(cl_m - cl_t))),
        "cd_rel_rmse": float(np.sqrt(np.mean(((cd_m - cd_t) / cd_t) ** 2))),
    }


def run_sensitivity(
    plant: AeroModel,
    vehicle: Vehicle,
    tracks: Iterable[Track],
    controllers: Iterable[ControllerConfig],
    cases: Iterable[Case] = DEFAULT_CASES,
    sim: SimConfig | None = None,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> list[dict]:
    """One row per (track, controller, case): lap time and energies, and their change against the perfect decider
    (the first case should be the perfect one; it is added if missing)."""
    sim = sim or SimConfig(method="qss", compare_fixed=False)
    cases = list(cases)
    if not cases or cases[0] != Case("perfect"):
        cases = [Case("perfect")] + [c for c in cases if c != Case("perfect")]
    controllers = list(controllers)
    c0 = controllers[0]
    box = {
        "alpha_deg": (c0.alpha_min_deg, c0.alpha_max_deg),
        "camber": (c0.camber_min, c0.camber_max),
        "re": (max(plant.envelope["re"][0], 2e5), min(plant.envelope["re"][1], 1.2e6)),
    }
    deciders = {c.label: DegradedAero(plant, c.cl_bias, c.cd_bias, c.cl_noise, c.cd_noise, seed) for c in cases}
    errors = {label: model_error(d, plant, box) for label, d in deciders.items()}
    rows = []
    for track in tracks:
        for cfg in controllers:
            ref = None
            for case in cases:
                ctl = build_controller(cfg, deciders[case.label], vehicle, track)
                m = simulate_lap(track, vehicle, ctl, plant, sim, seed=seed).metrics
                row = {"track": track.name, "controller": cfg.kind, **asdict(case), **errors[case.label]}
                row.update({k: m[k] for k in LAP_KEYS})
                if ref is None:
                    ref = row
                row["d_lap_time_s"] = row["lap_time_s"] - ref["lap_time_s"]
                row["d_lap_time_pct"] = 100.0 * row["d_lap_time_s"] / ref["lap_time_s"]
                row["d_energy_propulsive_kj"] = row["energy_propulsive_kj"] - ref["energy_propulsive_kj"]
                rows.append(row)
                if progress is not None:
                    progress(f"{track.name} {cfg.kind} {case.label}: {row['lap_time_s']:.3f} s")
    return rows


def format_table(rows: list[dict]) -> str:
    head = (
        f"{'track':<10} {'controller':<10} {'case':<24} {'CL rmse':>7} {'CD rel':>6} {'lap [s]':>8} "
        f"{'dlap [s]':>8} {'dlap %':>7} {'dE_prop [kJ]':>12} {'E_wing true/believed [kJ]':>26}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['track']:<10} {r['controller']:<10} {r['label']:<24} {r['cl_rmse']:>7.3f} {r['cd_rel_rmse']:>6.2f} "
            f"{r['lap_time_s']:>8.3f} {r['d_lap_time_s']:>+8.3f} {r['d_lap_time_pct']:>+7.3f} "
            f"{r['d_energy_propulsive_kj']:>+12.1f} "
            f"{r['energy_wing_drag_kj']:>12.1f} / {r['energy_wing_drag_believed_kj']:<11.1f}"
        )
    return "\n".join(lines)


def plot_sensitivity(rows: list[dict], path: str | Path) -> Path:
    """Lap-time change against the decider's CL and CD bias (one line per track x controller), noise cases as
    markers at their CL RMS error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from aerorom.io import save_figure

    fig, axes = plt.subplots(1, 3, figsize=(14, 4), sharey=True)
    groups = sorted({(r["track"], r["controller"]) for r in rows})
    for track, kind in groups:
        g = [r for r in rows if r["track"] == track and r["controller"] == kind]
        label = f"{track} / {kind}"
        for ax, key in ((axes[0], "cl_bias"), (axes[1], "cd_bias")):
            other = "cd_bias" if key == "cl_bias" else "cl_bias"
            pts = sorted(
                (r[key], r["d_lap_time_s"]) for r in g if r[other] == 0 and r["cl_noise"] == 0 and r["cd_noise"] == 0
            )
            if pts:
                ax.plot(*zip(*[(100 * x, y) for x, y in pts]), marker="o", label=label)
        noisy = [(r["cl_rmse"], r["d_lap_time_s"]) for r in g if r["cl_noise"] > 0 or r["cd_noise"] > 0]
        axes[2].plot(*zip(*sorted([(0.0, 0.0)] + noisy)), marker="s", label=label)
    axes[0].set_xlabel("decider CL bias [%]")
    axes[1].set_xlabel("decider CD bias [%]")
    axes[2].set_xlabel("decider smooth noise: CL RMS error [-]")
    axes[0].set_ylabel("lap time change vs perfect decider [s]")
    for ax in axes:
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Lap-time sensitivity to the controller's aero-model error (plant: XFOIL table)")
    out = save_figure(path, fig)
    plt.close(fig)
    return out


def envelope_survey(
    decider: AeroModel,
    plant: AeroModel,
    vehicles: dict[str, Vehicle],
    tracks: Iterable[Track],
    controller: ControllerConfig,
    sim: SimConfig | None = None,
) -> list[dict]:
    """Per (vehicle, track): the controller's share of queries outside the decider's envelope, and the Re range."""
    sim = sim or SimConfig(method="qss", compare_fixed=False)
    rows = []
    tracks = list(tracks)
    for name, vehicle in vehicles.items():
        for track in tracks:
            ctl = build_controller(controller, decider, vehicle, track)
            r = simulate_lap(track, vehicle, ctl, plant, sim)
            rows.append(
                {
                    "vehicle": name,
                    "track": track.name,
                    "rom_out_of_envelope_frac": r.metrics["rom_out_of_envelope_frac"],
                    "re_min": float(r.trace["re"].min()),
                    "re_max": float(r.trace["re"].max()),
                    "lap_time_s": r.metrics["lap_time_s"],
                }
            )
    return rows

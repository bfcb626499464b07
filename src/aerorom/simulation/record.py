"""What every lap solver shares: the lap record a solver returns, the log of the controller's decisions, the timed
decision and the errors a lap can end with. The QSS solver (:mod:`.qss`), the oracle (:mod:`.oracle`) and the ODE
(:mod:`.ode`) import it; it imports none of them."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from aerorom.simulation.control import Decision, Observation, WingController


class CarStopped(RuntimeError):
    """The car cannot keep moving (no power, too steep a loss): the message says where."""


class LimitViolation(RuntimeError):
    """A solved lap uses more grip or power than the car has (energy from nowhere): a solver bug, never a result."""


@dataclass
class ControlLog:
    """Every controller decision of a lap: when, where, what (alpha [deg] and the shape setting), how long it took,
    how many queries left the envelope."""

    t: list = field(default_factory=list)
    s: list = field(default_factory=list)
    alpha_deg: list = field(default_factory=list)
    shape: list = field(default_factory=list)
    front_flap_deg: list = field(default_factory=list)  # a front wing's flap [deg] (empty without one)
    step_s: list = field(default_factory=list)
    queries: int = 0
    out_of_envelope: int = 0

    def record(self, t: float, s: float, decision: Decision, seconds: float) -> None:
        """Log one decision taken at time t [s] and distance s [m] that took `seconds` [s] to compute."""
        self.t.append(t)
        self.s.append(s)
        self.alpha_deg.append(decision.alpha_deg)
        self.shape.append(decision.shape)
        if decision.front_flap_deg is not None:
            self.front_flap_deg.append(decision.front_flap_deg)
        self.step_s.append(seconds)
        self.queries += decision.queries
        self.out_of_envelope += decision.out_of_envelope


def timed_decision(controller: WingController, obs: Observation, dt: float) -> tuple[Decision, float]:
    """The controller's decision for the next period dt [s] and the wall time [s] it took."""
    start = time.perf_counter()
    decision = controller.decide(obs, dt)
    return decision, time.perf_counter() - start


@dataclass
class QssLap:
    """A quasi-steady lap (the QSS solver's or the oracle's; the ODE's speed plan): the speed profile and the wing
    schedule it was computed with, on the solver's nodes. s [m], v [m/s], t [s], alpha_deg [deg], shape (the wing's
    shape setting: camber [chord] or flap [deg]), headwind [m/s], cl_wing / cd_wing the wing's 3D coefficients,
    v_limit [m/s] the cornering limit, kappa [1/m]."""

    s: np.ndarray
    v: np.ndarray
    t: np.ndarray
    alpha_deg: np.ndarray
    shape: np.ndarray
    headwind: np.ndarray
    cl_wing: np.ndarray
    cd_wing: np.ndarray
    v_limit: np.ndarray
    kappa: np.ndarray
    closed: bool
    log: ControlLog
    re_wing: np.ndarray | None = None  # the Reynolds number cl_wing/cd_wing were taken at (the previous profile's)
    # a car with a front wing: its flap [deg] and its 3D coefficients at the nodes (None: the car has none)
    front_flap_deg: np.ndarray | None = None
    cl_front: np.ndarray | None = None
    cd_front: np.ndarray | None = None

    @property
    def front(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The front wing's (cl, cd) at the nodes, or None."""
        return None if self.cl_front is None or self.cd_front is None else (self.cl_front, self.cd_front)

    @property
    def lap_time(self) -> float:
        """The lap time [s]."""
        return float(self.t[-1])

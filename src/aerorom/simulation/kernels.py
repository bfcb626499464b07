"""The car's grip and acceleration limits as compiled kernels (numba): the inner loop of every lap solver.

One implementation of each force law: ``Vehicle.forces_fy``, ``Vehicle.accel_limit`` and friends call these
functions on floats (the ODE's right-hand side, the QSS passes) and the ``*_along`` loops run the very same functions
over arrays (the QSS passes' batched steps, the limits check, the trace), so a scalar and an array answer are the same
float by construction.

Compiled without fast-math, so every operation is the IEEE one in the order written. ``cache=True`` keeps the machine
code beside this file (or in numba's user cache dir), so only a fresh installation compiles (once, at import).

The car enters as one float64 vector (``Vehicle._kernel_constants``, laid out by the ``K_*`` indices below) and
the power unit's wheel-force table (``Vehicle._drive_array``, on a DRIVE_TABLE_STEP speed grid).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Explicit signatures: compiled (or loaded from the cache) once at import, and a caller's ints or numpy scalars are
# converted to float64 instead of compiling another specialisation on the first call with them. "f8[::1]": a
# C-contiguous 1-D float64 array.

# Vehicle._kernel_constants' layout (compile-time constants inside the kernels)
(
    K_MU_SENS,  # mu drop per N of tyre load above the reference
    K_F0,  # tyre reference load [N]
    K_MU_X_FRONT,
    K_MU_Y_FRONT,
    K_MU_X_REAR,
    K_MU_Y_REAR,
    K_WEAK_FRONT_BRAKE,  # 1.0: the front axle brakes only as hard as its inner tyre can
    K_LO_MU_X_FRONT,  # the floored mu (MU_FLOOR_FRACTION of each reference mu)
    K_LO_MU_Y_FRONT,
    K_LO_MU_X_REAR,
    K_LO_MU_Y_REAR,
    K_MASS,  # [kg]
    K_STATIC_FRONT,  # static load per front tyre [N]
    K_STATIC_REAR,
    K_CLA_FRONT,  # body lift area on the front axle [m^2]
    K_CLA_REAR_BODY,  # body lift area on the rear axle [m^2] (the wing's comes on top)
    K_LONG,  # longitudinal load transfer per tyre [N per m/s^2]
    K_LAT_FRONT,  # lateral load transfer per front tyre [N per m/s^2]
    K_LAT_REAR,
    K_SHARE_FRONT,  # the front axle's share of the lateral force (static weight share)
    K_SHARE_REAR,
    K_REAR_DRIVEN,  # 1.0: rear-wheel drive, 0.0: both axles drive
    K_HALF_RHO,  # 0.5 rho [kg/m^3]
    K_WING_AREA,  # [m^2]
    K_BODY_CDA,  # [m^2]
    K_ROLLING,  # rolling resistance coefficient
    K_WEIGHT,  # m g [N]
    K_CLA_BODY,  # whole body lift area [m^2]
    K_TYRE_FLOOR,  # the load a lifted tyre keeps [N]
    K_DRIVE_STEP,  # the drive table's speed step [m/s]
    K_FRONT_WING_AREA,  # a front wing's planform [m^2] (0: the car has only the rear wing)
    N_CONSTANTS,
) = range(32)


@njit("UniTuple(f8, 5)(f8[::1], f8, f8, f8, f8, f8)", cache=True)
def grip(k, q, fy, wing_cla, front_cla, a_x):
    """Axle grip at dynamic pressure q [Pa], lateral force fy [N] and longitudinal acceleration a_x [m/s^2] (load
    transfer), the rear wing's lift area wing_cla [m^2] on the rear axle and a front wing's front_cla [m^2] on the
    front axle (0.0 without one: adding it then changes no float).

    Returns (lateral usage front, rear, traction left, braking left, braking with no lateral load), all in N except
    the usages (lateral demand over the axle's lateral potential; >= 1: the axle slides). Per tyre the load is
    static + aero +- longitudinal and lateral transfer (floored at K_TYRE_FLOOR), its potential
    max(mu - sens (load - f0), floor mu) * load; per axle a friction ellipse (exponent 2).
    """
    sens, f0 = k[K_MU_SENS], k[K_F0]
    mxf, myf, mxr, myr = k[K_MU_X_FRONT], k[K_MU_Y_FRONT], k[K_MU_X_REAR], k[K_MU_Y_REAR]
    lo_mxf, lo_myf, lo_mxr, lo_myr = k[K_LO_MU_X_FRONT], k[K_LO_MU_Y_FRONT], k[K_LO_MU_X_REAR], k[K_LO_MU_Y_REAR]
    fy_abs = fy if fy >= 0.0 else -fy
    ay = fy_abs / k[K_MASS]
    base_f = k[K_STATIC_FRONT] + 0.5 * q * (k[K_CLA_FRONT] + front_cla) - k[K_LONG] * a_x
    base_r = k[K_STATIC_REAR] + 0.5 * q * (k[K_CLA_REAR_BODY] + wing_cla) + k[K_LONG] * a_x
    df, dr = k[K_LAT_FRONT] * ay, k[K_LAT_REAR] * ay
    floor = k[K_TYRE_FLOOR]
    fi = max(base_f - df, floor)
    fo = max(base_f + df, floor)
    ri = max(base_r - dr, floor)
    ro = max(base_r + dr, floor)
    d_fi, d_fo, d_ri, d_ro = sens * (fi - f0), sens * (fo - f0), sens * (ri - f0), sens * (ro - f0)
    py_f = max(myf - d_fi, lo_myf) * fi + max(myf - d_fo, lo_myf) * fo
    py_r = max(myr - d_ri, lo_myr) * ri + max(myr - d_ro, lo_myr) * ro
    px_fi = max(mxf - d_fi, lo_mxf) * fi
    px_f = px_fi + max(mxf - d_fo, lo_mxf) * fo
    px_f_brake = 2.0 * px_fi if k[K_WEAK_FRONT_BRAKE] != 0.0 else px_f
    px_r = max(mxr - d_ri, lo_mxr) * ri + max(mxr - d_ro, lo_mxr) * ro
    u_f = fy_abs * k[K_SHARE_FRONT] / py_f
    u_r = fy_abs * k[K_SHARE_REAR] / py_r
    ell_f = math.sqrt(1.0 - u_f * u_f) if u_f < 1.0 else 0.0
    ell_r = math.sqrt(1.0 - u_r * u_r) if u_r < 1.0 else 0.0
    traction = px_r * ell_r if k[K_REAR_DRIVEN] != 0.0 else px_r * ell_r + px_f * ell_f
    return u_f, u_r, traction, px_f_brake * ell_f + px_r * ell_r, px_f_brake + px_r


@njit("f8(f8[::1], f8[::1], f8)", cache=True)
def drive_force(k, table, speed):
    """Largest tractive force [N] of the power unit at this speed [m/s] (>= 0): linear in the table."""
    x = speed / k[K_DRIVE_STEP]
    i = int(x)
    last = table.size - 2
    if i > last:
        return table[-1]
    return table[i] + (x - i) * (table[i + 1] - table[i])


@njit("f8(f8, f8)", cache=True)
def aitken(a1, a2):
    """Fixed point of a = g(a) from the plain iterates a1 = g(0), a2 = g(a1) (Aitken's delta-squared): exact for a
    linear g. Falls back to a2 if the iterates are not those of a contraction (then the step is not trusted)."""
    denom = a2 - 2.0 * a1  # a0 = 0
    if denom == 0.0:
        return a2
    ratio = (a2 - a1) / a1 if a1 != 0.0 else 1.0
    if not -0.5 < ratio < 0.5:  # not a clear contraction: keep the plain iterate
        return a2
    return a2 - (a2 - a1) ** 2 / denom


@njit("f8(f8[::1], f8, f8, f8, f8, f8)", cache=True)
def steerable_accel(k, q, fy, wing_cla, front_cla, a_x):
    """a_x [m/s^2], or less if accelerating at a_x unloads the front axle so far that it can no longer carry its
    share of fy (the car would run wide): the front's lateral usage is close to linear in a_x, so one secant step."""
    if a_x <= 0.0 or k[K_LONG] == 0.0:
        return a_x
    u_acc = grip(k, q, fy, wing_cla, front_cla, a_x)[0]
    if u_acc <= 1.0:
        return a_x
    u_0 = grip(k, q, fy, wing_cla, front_cla, 0.0)[0]
    if u_0 >= 1.0:
        return 0.0
    return a_x * (1.0 - u_0) / (u_acc - u_0) * (1.0 - 1e-3)


@njit("f8(f8[::1], f8[::1], f8, f8, f8, f8, f8, f8, f8, b1)", cache=True)
def accel_limit(k, table, speed, airspeed, kappa, cl_wing, cd_wing, cl_front, cd_front, braking):
    """Largest acceleration (or, braking, deceleration) [m/s^2] while following curvature kappa [1/m] at this speed
    and airspeed [m/s], with the rear wing's 3D coefficients cl_wing, cd_wing and a front wing's cl_front, cd_front
    (0.0 without one).

    The loads depend on the acceleration itself (longitudinal load transfer), a fixed point a = g(a): two plain
    steps from a = 0 and Aitken's extrapolation of them. g is linear in a while no tyre floor or kink binds
    (constant mu), so the extrapolation is then the exact fixed point (two plain steps alone would be 3 % short for
    the F1 car's rear-wheel traction, whose contraction factor mu_x h / l is 0.18); with load-sensitive mu it is
    within ~1e-4 of it.
    """
    m = k[K_MASS]
    q = k[K_HALF_RHO] * airspeed * abs(airspeed)
    wing_cla = k[K_WING_AREA] * cl_wing
    front_cla = k[K_FRONT_WING_AREA] * cl_front
    fy = m * speed * speed * kappa
    resist = q * (k[K_BODY_CDA] + k[K_WING_AREA] * cd_wing + k[K_FRONT_WING_AREA] * cd_front) + k[K_ROLLING] * (
        k[K_WEIGHT] + q * (k[K_CLA_BODY] + wing_cla + front_cla)
    )
    if braking:
        a1 = (grip(k, q, fy, wing_cla, front_cla, 0.0)[3] + resist) / m
        if k[K_LONG] == 0.0:
            return a1
        a2 = (grip(k, q, fy, wing_cla, front_cla, -a1)[3] + resist) / m
        return aitken(a1, a2)
    drive = drive_force(k, table, speed)
    g1 = grip(k, q, fy, wing_cla, front_cla, 0.0)[2]
    a1 = (min(drive, g1) - resist) / m
    if k[K_LONG] == 0.0 or drive <= g1 or a1 <= 0.0:  # power-limited (traction only grows with a > 0)
        return steerable_accel(k, q, fy, wing_cla, front_cla, a1)
    g2 = grip(k, q, fy, wing_cla, front_cla, a1)[2]
    a2 = (min(drive, g2) - resist) / m
    a = min(aitken(a1, a2), (drive - resist) / m)
    return steerable_accel(k, q, fy, wing_cla, front_cla, a)


@njit("f8[::1](f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], b1)", cache=True)
def accel_limits_along(k, table, speed, airspeed, kappa, cl_wing, cd_wing, cl_front, cd_front, braking):
    """accel_limit over 1-D float64 arrays of one length: the same function, element by element."""
    out = np.empty(speed.size)
    for i in range(speed.size):
        out[i] = accel_limit(
            k, table, speed[i], airspeed[i], kappa[i], cl_wing[i], cd_wing[i], cl_front[i], cd_front[i], braking
        )
    return out


@njit("f8[:, ::1](f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1])", cache=True)
def grips_along(k, q, fy, wing_cla, front_cla, a_x):
    """grip over 1-D float64 arrays of one length: an array (5, n) of its five outputs, element by element."""
    out = np.empty((5, q.size))
    for i in range(q.size):
        out[0, i], out[1, i], out[2, i], out[3, i], out[4, i] = grip(k, q[i], fy[i], wing_cla[i], front_cla[i], a_x[i])
    return out


@njit("f8[::1](f8[::1], f8[::1], f8[::1])", cache=True)
def drive_forces_along(k, table, speed):
    """drive_force over a 1-D float64 array of speeds [m/s]."""
    out = np.empty(speed.size)
    for i in range(speed.size):
        out[i] = drive_force(k, table, speed[i])
    return out

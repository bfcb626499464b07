"""Drive the real XFOIL binary headless: one process per polar, killed on timeout, crashes reported with context.

Each polar is one XFOIL session driven a command at a time (XFOIL prints a prompt and blocks on stdin after each
command): graphics off, viscous at the given Re and Ncrit, ``ITER`` raised, ``PACC`` into a polar file, then an
upward sweep from 0 deg, ``INIT``, and a downward sweep, so both branches start from an attached solution. The
runner sees which angle did not converge (XFOIL leaves it out of the polar file) and abandons a branch after a
few failures in a row, which past stall would each cost the full iteration budget.

Debian's xfoil is built with gfortran floating-point traps and dies with SIGFPE at the first viscous point; a
tiny preload shim (``_native/nofpe.c``) turns the trap set-up into a no-op. It is shipped as C source and built
with the system C compiler on first use into a cache directory (``$AEROROM_CACHE`` or ``~/.cache/aerorom``).

The XFOIL executable is ``$AEROROM_XFOIL`` if set (tests point it at deliberately broken scripts), else ``xfoil``
on ``PATH``.

Sections. An airfoil label is a NACA code (``NACA2412``, ``NACA23012``: XFOIL's own ``NACA`` command), a
fractional-camber NACA 4-digit label (``NACA1.5412``: coordinates from :mod:`aerorom.data.naca`), or a coordinate
section (:mod:`aerorom.data.coordinates`): a UIUC database name such as ``s1223``, or the path of a Selig or
Lednicer file (a ``/`` or ``.dat`` in it). Both coordinate kinds are checked, written to ``foil.dat`` and ``LOAD``ed.
A coordinate section's label (in polar file names) is its database name or its file's stem.

Flaps. A plain flap is not part of the label but a job field (``flap_deg``, degrees, positive trailing edge down;
``hinge_x``, x/c, default 0.75). It is applied to XFOIL's buffer airfoil with ``GDES`` -> ``FLAP``, the hinge on the
camber line (XFOIL's y/t = 0.5: halfway between the upper and lower surface at the hinge x), then ``EXEC`` and
``PANE``. A flapped polar's file name carries the flap (``s1223_F10_Re500000_N9.pol``; ``H0.8`` after it for a
hinge other than 0.75). Jobs without a flap give the keystrokes, file names and input digests they always had.
"""

from __future__ import annotations

import hashlib
import math
import os
import re as _re
import select
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import IO, Any

import numpy as np
from tqdm.auto import tqdm

from aerorom.data import coordinates, naca
from aerorom.io import atomic_path

DEFAULT_ITER = 150
DEFAULT_TIMEOUT_S = 120.0
DEFAULT_STOP_AFTER = 3  # consecutive non-converged angles that end a branch
# Whole-process XFOIL seconds per requested point (start-up, paneling and non-converged angles included), measured
# on this project's shared 2-core machine: 0.03 for the paper's -5..15 deg sweeps, ~0.042 for sweeps into stall
# (-8..20 deg, Re down to 1.5e5: metrics/data/wing.json). The larger figure is used, so the estimate printed before a
# generation errs on the long side.
TYPICAL_SECONDS_PER_POINT = 0.042

DEFAULT_HINGE_X = 0.75  # flap hinge, x/c: a 25 % chord plain flap
MAX_FLAP_DEG = 45.0  # beyond this XFOIL's FLAP folds the contour onto itself at the hinge

_NACA_RE = _re.compile(r"^\s*NACA\s*(\d{4,5})\s*$", _re.IGNORECASE)
_POLAR_NAME = "polar.pol"  # XFOIL writes here, inside a private temporary directory
_COORD_NAME = "foil.dat"  # coordinate airfoils: LOADed from here (short, relative to XFOIL's working directory)


class XfoilError(RuntimeError):
    """XFOIL could not produce a polar; the message names the airfoil, Re and what happened."""


class XfoilTimeout(XfoilError):
    """XFOIL did not finish within the time limit and was killed."""


class XfoilCrash(XfoilError):
    """XFOIL exited abnormally (signal or non-zero status) or wrote no polar."""


class XfoilSetupError(XfoilError):
    """XFOIL or the FPE shim is unavailable (binary missing, compiler missing or failing)."""


class XfoilBatchError(XfoilError):
    """Some polars of a batch failed; ``failures`` lists them, ``results`` holds the ones that finished."""

    def __init__(self, failures: list[tuple[PolarJob, XfoilError]], results: list[PolarResult]):
        self.failures = failures
        self.results = results
        lines = [f"{len(failures)} of {len(failures) + len(results)} XFOIL polars failed:"]
        lines += [f"  - {err}" for _, err in failures]
        super().__init__("\n".join(lines))


# ----------------------------------------------------------------------------------------------------------------
# Environment: the executable and the FPE shim


def xfoil_executable() -> str:
    """The XFOIL binary to run: ``$AEROROM_XFOIL`` or ``xfoil`` on PATH."""
    configured = os.environ.get("AEROROM_XFOIL")
    candidate = configured or shutil.which("xfoil")
    if not candidate or not (os.path.isfile(candidate) and os.access(candidate, os.X_OK)):
        where = f"AEROROM_XFOIL={configured!r}" if configured else "'xfoil' on PATH"
        raise XfoilSetupError(f"XFOIL executable not found ({where}); install it with `sudo apt-get install xfoil`")
    return candidate


_shim_lock = threading.Lock()


def fpe_shim() -> Path:
    """Path of the compiled no-FPE-trap shim, building it on first use (atomically, keyed by the source hash)."""
    source = resources.files("aerorom.data").joinpath("_native/nofpe.c").read_bytes()
    digest = hashlib.sha256(source).hexdigest()[:12]
    target = Path(os.environ.get("AEROROM_CACHE") or Path.home() / ".cache" / "aerorom") / f"nofpe-{digest}.so"
    with _shim_lock:
        if target.exists():
            return target
        compiler = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
        if not compiler:
            raise XfoilSetupError(
                "cannot build the XFOIL FPE shim: no C compiler found (install gcc, or set CC); "
                "Debian's xfoil crashes with SIGFPE without it"
            )
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="nofpe-") as work:
            src = Path(work) / "nofpe.c"
            src.write_bytes(source)
            with atomic_path(target) as tmp:
                proc = subprocess.run(
                    [compiler, "-shared", "-fPIC", "-O2", "-o", str(tmp), str(src)], capture_output=True, text=True
                )
                if proc.returncode != 0:
                    raise XfoilSetupError(
                        f"building the XFOIL FPE shim with {compiler} failed (exit {proc.returncode}):\n"
                        f"{proc.stderr.strip()}"
                    )
    return target


# ----------------------------------------------------------------------------------------------------------------
# One polar


def polar_filename(
    airfoil: str, re: float, ncrit: float = 9.0, flap_deg: float | None = None, hinge_x: float = DEFAULT_HINGE_X
) -> str:
    """Canonical raw polar name, e.g. ``NACA2412_Re1000000_N9.pol`` (the data contract); with a flap
    ``s1223_F10_Re500000_N9.pol`` (``F`` the deflection in degrees, then ``H`` the hinge x/c if it is not 0.75)."""
    flap = ""
    if flap_deg is not None:
        flap_commands(flap_deg, hinge_x)  # the same checks as the run's
        flap = f"_F{flap_deg:g}" + (f"H{hinge_x:g}" if hinge_x != DEFAULT_HINGE_X else "")
    return f"{_airfoil_label(airfoil)}{flap}_Re{int(round(re))}_N{ncrit:g}.pol"


def _airfoil_label(airfoil: str) -> str:
    match = _NACA_RE.match(airfoil)
    if match:
        return f"NACA{match.group(1)}"
    try:
        return naca.section_label(*naca.naca4_params(airfoil))
    except ValueError:
        pass
    # not a NACA label: a coordinate section; an unknown name is "unsupported airfoil ..." with close names
    return coordinates.section_name(airfoil)


def _is_naca(airfoil: str) -> bool:
    """True for labels XFOIL's NACA command or :mod:`aerorom.data.naca` build, False for coordinate sections."""
    if _NACA_RE.match(airfoil):
        return True
    try:
        naca.naca4_params(airfoil)
    except ValueError:
        return False
    return True


def coordinate_file(airfoil: str, load: bool | None = None) -> str | None:
    """The coordinate file XFOIL ``LOAD``s for ``airfoil``, or None when its ``NACA`` command builds it.

    Plain 4/5-digit codes use XFOIL's built-in ``NACA`` command; any other label (fractional camber, e.g.
    ``NACA1.5412``) is written with :func:`aerorom.data.naca.naca4_coordinates`, XFOIL's own construction, so both
    paths give identical polars for integer codes. ``load=True`` forces the coordinate path for a plain 4-digit
    code (to check that agreement); ``load=False`` forbids it. A coordinate section (a database name or a file)
    is its checked contour (:func:`aerorom.data.coordinates.read_coordinates`), written the same way.
    """
    label = _airfoil_label(airfoil)
    if not _is_naca(airfoil):
        if load is False:
            raise ValueError(f"{airfoil!r} is a coordinate section: XFOIL's NACA command cannot build it")
        rows = "".join(f" {x:.9f} {y: .9f}\n" for x, y in coordinates.read_coordinates(airfoil))
        return f"{label}\n{rows}"
    plain = bool(_NACA_RE.match(label))
    if load is None:
        load = not plain
    if not load:
        if not plain:
            raise ValueError(f"{airfoil!r} is not a plain NACA code: XFOIL's NACA command cannot build it")
        return None
    if len(label) != 8 and "." not in label:
        raise ValueError(f"{airfoil!r}: coordinates are written for NACA 4-digit sections only")
    rows = "".join(f" {x:.9f} {y: .9f}\n" for x, y in naca.coordinates_for(label))
    return f"{label}\n{rows}"  # the name line first, so XFOIL's LOAD asks no question


def _describe(airfoil: str, re: float, ncrit: float, flap_deg: float | None = None) -> str:
    flap = "" if flap_deg is None else f" with a {flap_deg:g} deg flap"
    return f"{airfoil}{flap} at Re={re:.4g}, Ncrit={ncrit:g}"


def sweep_order(alphas: Sequence[float]) -> tuple[list[float], list[float]]:
    """Split angles into an upward branch (>= 0, ascending) and a downward one (< 0, descending).

    Both branches start next to 0 deg, where the boundary layer is attached and XFOIL converges from its
    initial guess; each later point starts from its converged neighbour.
    """
    values = sorted({round(float(a), 6) for a in alphas})
    return [a for a in values if a >= 0], [a for a in reversed(values) if a < 0]


def setup_commands(
    airfoil: str,
    re: float,
    ncrit: float = 9.0,
    iter: int = DEFAULT_ITER,
    load: bool | None = None,
    flap_deg: float | None = None,
    hinge_x: float = DEFAULT_HINGE_X,
) -> list[str]:
    """XFOIL keystrokes before the sweep: graphics off, the geometry (``NACA`` command, or ``LOAD`` of the
    :func:`coordinate_file` ``foil.dat`` and ``PANE`` as ``NACA`` does; with ``flap_deg``, the flap of
    :func:`flap_commands` and ``PANE``), viscous at ``re``, the polar to ``polar.pol``.
    """
    # the empty lines leave a menu: PLOP (no graphics window), VPAR (after Ncrit), PACC (no dump file)
    commands = ["PLOP", "G F", "", *_geometry(airfoil, load, flap_deg, hinge_x), "OPER", "VPAR", f"N {ncrit:g}", ""]
    return commands + [f"VISC {re:.6g}", f"ITER {int(iter)}", "PACC", _POLAR_NAME, ""]


def _geometry(airfoil: str, load: bool | None, flap_deg: float | None, hinge_x: float) -> list[str]:
    """The keystrokes that leave XFOIL's current (panelled) airfoil set to the section, flapped if asked."""
    build = _build(airfoil, load)
    if flap_deg is None:  # the unflapped keystrokes, as they always were (the committed polars' digests)
        return build + ["PANE"] if build[0].startswith("LOAD") else build
    return build + flap_commands(flap_deg, hinge_x) + ["PANE"]


def _build(airfoil: str, load: bool | None) -> list[str]:
    """The keystroke that puts the section into XFOIL's buffer: ``LOAD`` of ``foil.dat`` or ``NACA`` with its digits."""
    if coordinate_file(airfoil, load) is not None:
        return [f"LOAD {_COORD_NAME}"]
    return [f"NACA {_airfoil_label(airfoil)[4:]}"]


def flap_commands(flap_deg: float, hinge_x: float = DEFAULT_HINGE_X) -> list[str]:
    """XFOIL keystrokes that deflect a plain flap of the buffer airfoil and make it the current airfoil.

    Parameters
    ----------
    flap_deg : float
        Deflection [deg], positive trailing edge down, within +-``MAX_FLAP_DEG``.
    hinge_x : float
        Hinge position [x/c], in (0, 1); the hinge lies on the camber line there.

    Returns
    -------
    list of str
        ``GDES``, ``FLAP``, hinge x, ``999`` (XFOIL then asks for y/t instead of y), ``0.5`` (y/t: halfway between
        the upper and lower surface at the hinge x, the camber line), the deflection, ``EXEC`` (current airfoil <=
        buffer), and an empty line back to the top level. Follow with ``PANE`` to re-panel the flapped contour.
    """
    if not (math.isfinite(flap_deg) and abs(flap_deg) <= MAX_FLAP_DEG):
        raise ValueError(f"flap_deg={flap_deg!r} must be finite and within +-{MAX_FLAP_DEG:g} deg")
    if not (math.isfinite(hinge_x) and 0 < hinge_x < 1):
        raise ValueError(f"hinge_x={hinge_x!r} must be a chord fraction strictly between 0 and 1")
    return ["GDES", "FLAP", f"{hinge_x:g}", "999", "0.5", f"{flap_deg:g}", "EXEC", ""]


_PROMPT = _re.compile(rb"[A-Za-z]>[ \t]*$")  # every XFOIL prompt ends like ".OPERva   c>  ", then XFOIL blocks on stdin
_NOT_CONVERGED = b"VISCAL:  Convergence failed"


class _Ended(Exception):
    """XFOIL closed its output (exited or died) while a prompt was awaited."""


class _Session:
    """One XFOIL process driven a line at a time: send a command, read its output up to the next prompt.

    Driving it interactively (rather than piping a whole script) lets the runner see which angle failed to
    converge, time each angle, and stop a branch that has stalled for good.
    """

    def __init__(self, exe: str, env: dict, cwd: str, deadline: float):
        self.deadline = deadline
        self.output = bytearray()
        self.proc = subprocess.Popen(
            [exe],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            cwd=cwd,
            env=env,
            bufsize=0,
            start_new_session=True,
        )
        assert self.proc.stdin is not None and self.proc.stdout is not None  # both are PIPEs
        self.stdin: IO[bytes] = self.proc.stdin
        self.stdout: IO[bytes] = self.proc.stdout

    def _read_chunk(self) -> bool:
        """Append what XFOIL printed next to ``output``; False at end of output. Raises at the deadline."""
        remaining = self.deadline - time.monotonic()
        if remaining <= 0:
            raise subprocess.TimeoutExpired("xfoil", 0)
        fd = self.stdout.fileno()
        if select.select([fd], [], [], remaining)[0]:
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                return False
            self.output += chunk
        return True

    def wait_prompt(self) -> bytes:
        start = len(self.output)
        while not _PROMPT.search(self.output[max(start, len(self.output) - 80) :]):
            if not self._read_chunk():
                raise _Ended
        return bytes(self.output[start:])

    def command(self, line: str) -> bytes:
        try:
            self.stdin.write(line.encode() + b"\n")
        except BrokenPipeError:
            raise _Ended from None
        return self.wait_prompt()

    def finish(self) -> int:
        """Send QUIT and wait for the exit status (within the deadline)."""
        try:
            self.stdin.write(b"QUIT\n")
            self.stdin.close()
        except BrokenPipeError:
            pass
        while self._read_chunk():
            pass
        return self.proc.wait(timeout=max(self.deadline - time.monotonic(), 0.1))

    def text(self) -> str:
        return self.output.decode(errors="replace")


def _last_output(session: _Session, n: int = 12) -> str:
    lines = [ln.rstrip() for ln in session.text().splitlines() if ln.strip()]
    return "\nlast output:\n" + ("\n".join("    " + ln for ln in lines[-n:]) or "    (no output)")


def _exit_description(returncode: int) -> str:
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = f"signal {-returncode}"
        return f"killed by {name}"
    if returncode > 128:
        try:
            return f"exit status {returncode} ({signal.Signals(returncode - 128).name})"
        except ValueError:
            pass
    return f"exit status {returncode}"


def _kill(proc: subprocess.Popen) -> None:
    """Kill XFOIL's whole session (it and anything it spawned); a process that already ended is fine."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


@dataclass(frozen=True)
class PolarRun:
    """What one XFOIL polar run did, angle by angle (the polar file itself is at ``path``)."""

    path: Path
    point_seconds: dict[float, float]  # wall time XFOIL spent on each attempted angle
    failed: tuple[float, ...]  # attempted, did not converge (absent from the polar file)
    skipped: tuple[float, ...]  # not attempted: their branch had stalled (``stop_after`` failures in a row)


def run_polar(airfoil: str, re: float, alphas: Sequence[float], *args, **kwargs) -> Path:
    """:func:`run_polar_detailed` (same arguments), returning only the polar file (default: canonical name in the
    cwd)."""
    return run_polar_detailed(airfoil, re, alphas, *args, **kwargs).path


def run_polar_detailed(
    airfoil: str,
    re: float,
    alphas: Sequence[float],
    ncrit: float = 9.0,
    out_path: str | os.PathLike | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    iter: int = DEFAULT_ITER,
    stop_after: int = DEFAULT_STOP_AFTER,
    load: bool | None = None,
    flap_deg: float | None = None,
    hinge_x: float = DEFAULT_HINGE_X,
) -> PolarRun:
    """Run one XFOIL polar (the session of the module doc); return per-angle details.

    XFOIL runs in a private temporary directory, so a killed or crashed run leaves nothing at ``out_path``; the
    file is copied there byte for byte only after XFOIL exits cleanly. Non-converged angles are absent from it. A
    branch ends after ``stop_after`` consecutive failures. ``load``: see :func:`coordinate_file`. ``flap_deg``
    [deg, + trailing edge down] and ``hinge_x`` [x/c]: a plain flap (:func:`flap_commands`); None: no flap.
    """
    positive = all(v > 0 for v in (re, ncrit, timeout_s, iter, stop_after))
    if not (positive and math.isfinite(re) and math.isfinite(ncrit)):
        raise ValueError(
            f"bad XFOIL settings for {airfoil}: re={re}, ncrit={ncrit}, timeout_s={timeout_s}, "
            f"iter={iter}, stop_after={stop_after} must be finite and > 0"
        )
    what = _describe(airfoil, re, ncrit, flap_deg)
    if len(alphas) == 0:
        raise ValueError(f"no angles of attack given for {what}")
    bad = [a for a in alphas if not (math.isfinite(a) and abs(a) <= 90)]
    if bad:
        raise ValueError(f"angles of attack {bad} for {what} must be finite and within +-90 deg")
    if out_path is None:
        out = Path.cwd() / polar_filename(airfoil, re, ncrit, flap_deg, hinge_x)
    else:
        out = Path(out_path)
    setup = setup_commands(airfoil, re, ncrit, iter, load=load, flap_deg=flap_deg, hinge_x=hinge_x)
    up, down = sweep_order(alphas)
    exe = xfoil_executable()
    env = _xfoil_environment()
    times: dict[float, float] = {}
    failed: list[float] = []
    skipped: list[float] = []
    coordinates = coordinate_file(airfoil, load)
    with tempfile.TemporaryDirectory(prefix="aerorom-xfoil-") as work:
        if coordinates is not None:
            (Path(work) / _COORD_NAME).write_text(coordinates)
        session = _Session(exe, env, work, deadline=time.monotonic() + timeout_s)
        try:
            session.wait_prompt()
            for line in setup:
                session.command(line)
            for branch_index, branch in enumerate((up, down)):
                if branch_index == 1 and branch:
                    session.command("INIT")  # restart the downward branch from a fresh attached solution
                streak = 0
                for k, alpha in enumerate(branch):
                    if streak >= stop_after:
                        skipped.extend(branch[k:])
                        break
                    start = time.perf_counter()
                    reply = session.command(f"ALFA {alpha:g}")
                    times[alpha] = time.perf_counter() - start
                    streak = streak + 1 if _NOT_CONVERGED in reply else 0
                    if streak:
                        failed.append(alpha)
            session.command("PACC")  # close the polar file
            session.command("")  # back to the top-level menu
            returncode = session.finish()
        except subprocess.TimeoutExpired:
            _kill(session.proc)
            raise XfoilTimeout(
                f"XFOIL timed out after {timeout_s:g} s on {what} and was killed{_last_output(session)}"
            ) from None
        except _Ended:
            returncode = session.proc.wait()
            ended = f"XFOIL ended before finishing the polar on {what} ({_exit_description(returncode)})"
            raise XfoilCrash(ended + _last_output(session)) from None
        except BaseException:  # e.g. Ctrl-C: XFOIL runs in its own session and would outlive us
            _kill(session.proc)
            raise
        finally:
            for stream in (session.stdin, session.stdout):
                stream.close()
        if returncode != 0:
            raise XfoilCrash(f"XFOIL crashed on {what} ({_exit_description(returncode)}){_last_output(session)}")
        written = Path(work) / _POLAR_NAME
        if not written.exists():
            raise XfoilCrash(f"XFOIL exited normally on {what} but wrote no polar file{_last_output(session)}")
        with atomic_path(out) as tmp:
            shutil.copyfile(written, tmp)
    return PolarRun(out, times, tuple(failed), tuple(skipped))


def _xfoil_environment() -> dict[str, str]:
    """The environment XFOIL runs in: ours, with the FPE shim preloaded."""
    env = dict(os.environ)
    env["LD_PRELOAD"] = " ".join(p for p in (str(fpe_shim()), env.get("LD_PRELOAD", "")) if p)
    return env


# ----------------------------------------------------------------------------------------------------------------
# The flapped geometry XFOIL analyses

_HINGE = _re.compile(r"Flap hinge: x,y =\s*(\S+)\s+(\S+)")


@dataclass(frozen=True)
class FlapGeometry:
    """A section with a plain flap, as XFOIL builds it (:func:`flap_geometry`); coordinates in chords."""

    airfoil: str  # the section's label
    flap_deg: float  # deflection [deg], positive trailing edge down
    hinge_x: float  # hinge [x/c]
    hinge: tuple[float, float]  # the hinge point (x, y) [chords] XFOIL rotated about, as it printed it (5 decimals)
    buffer: np.ndarray  # (n, 2): XFOIL's buffer airfoil after FLAP (the input points, the flap's rotated)
    panels: np.ndarray  # (n_panel, 2): the panel nodes after PANE, what the solver sees


def flap_geometry(
    airfoil: str, flap_deg: float, hinge_x: float = DEFAULT_HINGE_X, timeout_s: float = 30.0
) -> FlapGeometry:
    """The flapped section XFOIL analyses: its own ``GDES`` -> ``FLAP`` of a polar job, the contour saved back.

    Parameters
    ----------
    airfoil : str
        A section label (see the module doc): NACA code, fractional NACA label, database name or file path.
    flap_deg : float
        Deflection [deg], positive trailing edge down.
    hinge_x : float
        Hinge [x/c], on the camber line.
    timeout_s : float
        Wall-time limit [s] of the XFOIL process.

    Returns
    -------
    FlapGeometry
        The hinge XFOIL used, its buffer airfoil after ``FLAP`` and ``EXEC`` (``SAVE``d before ``PANE``) and the
        panel nodes after ``PANE``, each TE -> upper -> LE -> lower -> TE, at 7 significant digits (XFOIL's SAVE).

    Notes
    -----
    XFOIL's FLAP (``xgdes.f``) rotates every buffer point aft of the surface break points rigidly about the hinge;
    on the side that opens (the upper one for a positive deflection) it fills the gap with points on a circular
    arc about the hinge, on the side that closes it drops the points the flap swallowed and adds one at the corner.
    So the contour is not a rotation of the input points alone, and it is read back from XFOIL rather than redone.
    """
    label = _airfoil_label(airfoil)
    # SAVE writes the current airfoil: after FLAP's EXEC the flapped buffer, after PANE the panel nodes
    flap = [*_build(airfoil, None), *flap_commands(flap_deg, hinge_x), "SAVE buffer.dat", "PANE", "SAVE panels.dat"]
    commands = ["PLOP", "G F", "", *flap]
    what = f"{label} with a {flap_deg:g} deg flap hinged at x/c={hinge_x:g}"
    with tempfile.TemporaryDirectory(prefix="aerorom-flap-") as work:
        coordinates_text = coordinate_file(airfoil)
        if coordinates_text is not None:
            (Path(work) / _COORD_NAME).write_text(coordinates_text)
        session = _Session(xfoil_executable(), _xfoil_environment(), work, deadline=time.monotonic() + timeout_s)
        try:
            session.wait_prompt()
            for line in commands:
                session.command(line)
            returncode = session.finish()
        except subprocess.TimeoutExpired:
            _kill(session.proc)
            raise XfoilTimeout(f"XFOIL timed out after {timeout_s:g} s on {what}{_last_output(session)}") from None
        except _Ended:
            returncode = session.proc.wait()
        finally:
            for stream in (session.stdin, session.stdout):
                stream.close()
        hinge = _HINGE.search(session.text())
        saved = [Path(work) / name for name in ("buffer.dat", "panels.dat")]
        if returncode != 0 or hinge is None or not all(path.exists() for path in saved):
            problem = _exit_description(returncode) if returncode != 0 else "no flap hinge or no saved contour"
            raise XfoilCrash(f"XFOIL failed to flap {what} ({problem}){_last_output(session)}")
        buffer, panels = (np.loadtxt(path, skiprows=1, ndmin=2) for path in saved)
    return FlapGeometry(label, flap_deg, hinge_x, (float(hinge.group(1)), float(hinge.group(2))), buffer, panels)


# ----------------------------------------------------------------------------------------------------------------
# Many polars in parallel


@dataclass(frozen=True)
class PolarJob:
    """One polar to compute: the arguments of :func:`run_polar`."""

    airfoil: str
    re: float
    alphas: tuple[float, ...]
    out_path: Path
    ncrit: float = 9.0
    timeout_s: float = DEFAULT_TIMEOUT_S
    iter: int = DEFAULT_ITER
    stop_after: int = DEFAULT_STOP_AFTER
    flap_deg: float | None = None  # plain flap deflection [deg, + trailing edge down]; None: no flap
    hinge_x: float = DEFAULT_HINGE_X  # its hinge [x/c], on the camber line (used only with flap_deg)


def input_digest(job: PolarJob) -> str:
    """SHA-256 of everything that decides XFOIL's input for ``job`` (keystrokes, a flap's among them, angles and,
    for coordinate airfoils, the coordinate file): same digest, same polar (XFOIL is deterministic)."""
    up, down = sweep_order(job.alphas)
    lines = setup_commands(job.airfoil, job.re, job.ncrit, job.iter, flap_deg=job.flap_deg, hinge_x=job.hinge_x)
    lines += [f"up {a:g}" for a in up] + [f"down {a:g}" for a in down] + [f"stop_after {job.stop_after}"]
    coordinates = coordinate_file(job.airfoil)
    if coordinates is not None:  # plain codes: nothing added, so their digests (and manifests) stay as they were
        lines += [f"{_COORD_NAME}:", coordinates]
    return hashlib.sha256("\n".join(lines).encode()).hexdigest()


@dataclass(frozen=True)
class PolarResult:
    job: PolarJob
    run: PolarRun
    seconds: float  # wall time of the whole XFOIL process for this polar

    @property
    def path(self) -> Path:
        return self.run.path


def _timed_run(job: PolarJob) -> PolarResult:
    start = time.perf_counter()
    run = run_polar_detailed(
        job.airfoil,
        job.re,
        job.alphas,
        job.ncrit,
        job.out_path,
        job.timeout_s,
        job.iter,
        job.stop_after,
        flap_deg=job.flap_deg,
        hinge_x=job.hinge_x,
    )
    return PolarResult(job, run, time.perf_counter() - start)


def run_polars(jobs: Iterable[PolarJob], workers: int | None = None, progress: bool = True) -> list[PolarResult]:
    """Run polars in parallel (one XFOIL process per worker thread), with a progress bar.

    Every job runs even if others fail; finished files stay on disk. If any failed, raises
    :class:`XfoilBatchError` listing each failure (airfoil, Re, cause) after the rest have finished.
    Results come back in job order.
    """
    jobs = list(jobs)
    if not jobs:
        return []
    fpe_shim()  # build once up front, not racily in every thread
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    with (
        ThreadPoolExecutor(max_workers=workers) as pool,
        tqdm(total=len(jobs), desc="XFOIL polars", unit="polar", disable=not progress) as bar,
    ):
        futures = {pool.submit(_timed_run, job): job for job in jobs}
        return gather(jobs, futures, as_completed(futures), bar)


def gather(jobs: list[PolarJob], futures: dict, completed: Iterable, bar: Any, finish=None) -> list[PolarResult]:
    """Every future's result as it completes (``finish(job, value)``, or the value itself), each failure noted on
    ``bar``; then the results in job order, or :class:`XfoilBatchError` listing the failures in job order."""
    results: list[PolarResult] = []
    failures: list[tuple[PolarJob, XfoilError]] = []
    for future in completed:
        job = futures[future]
        try:
            value = future.result()
        except XfoilError as err:
            failures.append((job, err))
            bar.write(f"FAILED: {str(err).splitlines()[0]}")
        else:
            results.append(value if finish is None else finish(job, value))
        bar.update(1)
    position = {id(job): i for i, job in enumerate(jobs)}
    results.sort(key=lambda r: position[id(r.job)])
    failures.sort(key=lambda f: position[id(f[0])])
    if failures:
        raise XfoilBatchError(failures, results)
    return results

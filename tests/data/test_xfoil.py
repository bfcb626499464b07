"""The XFOIL runner against the real binary (small sweeps) and against deliberately broken executables."""

from __future__ import annotations

import stat
import time
from pathlib import Path

import pytest

from aerorom.data import xfoil
from aerorom.data.polars import parse_polar

pytestmark = pytest.mark.xfoil


def fake_xfoil(tmp_path: Path, body: str) -> Path:
    """A shell script standing in for a *failing* XFOIL (the failure is what these tests provoke)."""
    script = tmp_path / "bin" / "xfoil"
    script.parent.mkdir(parents=True, exist_ok=True)
    script.write_text("#!/bin/sh\n" + body + "\n")
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return script


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir()) if directory.exists() else []


def test_real_sweep_writes_polar_with_both_branches(tmp_path):
    out = tmp_path / "polars" / xfoil.polar_filename("NACA2412", 1e6)
    path = xfoil.run_polar("NACA2412", 1e6, [-4, -2, 0, 2, 4, 6], ncrit=9, out_path=out, timeout_s=60)
    assert path == out and leftovers(out.parent) == ["NACA2412_Re1000000_N9.pol"]
    polar = parse_polar(out)
    assert polar.attrs["airfoil"] == "NACA 2412" and polar.attrs["re"] == pytest.approx(1e6)
    # upward branch first (0 .. 6), then the re-initialised downward branch (-2, -4)
    assert list(polar["alpha"]) == [0, 2, 4, 6, -2, -4]
    by_alpha = polar.set_index("alpha").sort_index()
    assert by_alpha["CL"].is_monotonic_increasing
    assert 0.15 < by_alpha.loc[0, "CL"] < 0.35  # cambered: positive lift at zero incidence
    assert (by_alpha["CD"] > 0.004).all() and (by_alpha["CD"] < 0.02).all()


def test_ncrit_is_applied(tmp_path):
    low = parse_polar(xfoil.run_polar("NACA0012", 5e5, [2.0], ncrit=4, out_path=tmp_path / "n4.pol"))
    high = parse_polar(xfoil.run_polar("NACA0012", 5e5, [2.0], ncrit=9, out_path=tmp_path / "n9.pol"))
    assert low.attrs["ncrit"] == 4 and high.attrs["ncrit"] == 9
    # earlier transition with the lower amplification factor: more turbulent wetted area, more drag
    assert low["CD"].iloc[0] > high["CD"].iloc[0]
    assert low["Top_Xtr"].iloc[0] < high["Top_Xtr"].iloc[0]


def test_rerun_is_byte_identical_to_committed_paper_polar(tmp_path):
    committed = Path(__file__).resolve().parents[2] / "data" / "raw" / "paper" / "NACA2412_Re1000000_N9.pol"
    alphas = [-5 + 0.5 * i for i in range(41)]
    fresh = xfoil.run_polar("NACA2412", 1e6, alphas, out_path=tmp_path / committed.name, iter=150)
    assert fresh.read_bytes() == committed.read_bytes()


# Answers every command with a prompt, like XFOIL, but never finishes an angle of attack.
HANGS_ON_ALFA = """printf ' XFOIL   c>  '
while read line; do
  case "$line" in ALFA*) echo "   a = $line"; sleep 30;; esac
  printf '\\n.OPERva   c>  '
done"""
# Plays XFOIL's prompts until QUIT, then exits normally without having written a polar.
NEVER_WRITES = """printf ' XFOIL   c>  '
while read line; do [ "$line" = QUIT ] && exit 0; printf '\\n XFOIL   c>  '; done"""


def test_hung_xfoil_is_killed_and_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("AEROROM_XFOIL", str(fake_xfoil(tmp_path, HANGS_ON_ALFA)))
    out_dir = tmp_path / "raw"
    start = time.perf_counter()
    with pytest.raises(xfoil.XfoilTimeout) as err:
        xfoil.run_polar("NACA4412", 3e5, [0, 1], out_path=out_dir / "x.pol", timeout_s=1.0)
    assert time.perf_counter() - start < 10
    message = str(err.value)
    assert "NACA4412" in message and "Re=3e+05" in message and "timed out after 1 s" in message
    assert "a = ALFA 0" in message  # last output lines are shown
    assert leftovers(out_dir) == []


@pytest.mark.parametrize(
    "body, expected",
    [
        ("kill -SEGV $$", "ended before finishing the polar on NACA1212 at Re=8e+05, Ncrit=9 (killed by SIGSEGV)"),
        ("echo 'Fortran runtime error: End of file' >&2; exit 2", "(exit status 2)\nlast output:\n    Fortran runtime"),
        (NEVER_WRITES, "XFOIL exited normally on NACA1212 at Re=8e+05, Ncrit=9 but wrote no polar file"),
    ],
)
def test_crashing_xfoil_reports_airfoil_and_re(tmp_path, monkeypatch, body, expected):
    monkeypatch.setenv("AEROROM_XFOIL", str(fake_xfoil(tmp_path, body)))
    out = tmp_path / "raw" / "x.pol"
    with pytest.raises(xfoil.XfoilCrash) as err:
        xfoil.run_polar("NACA1212", 8e5, [0], out_path=out, timeout_s=20)
    assert expected in str(err.value) and "NACA1212 at Re=8e+05" in str(err.value)
    assert not out.exists()


def test_crash_after_partial_polar_leaves_no_output(tmp_path, monkeypatch):
    # writes half a polar into its working directory, then dies like the untrapped FPE build does
    monkeypatch.setenv(
        "AEROROM_XFOIL", str(fake_xfoil(tmp_path, "printf ' Calculated polar for: X\\n' > polar.pol; kill -FPE $$"))
    )
    out = tmp_path / "raw" / "x.pol"
    with pytest.raises(xfoil.XfoilCrash, match="SIGFPE"):
        xfoil.run_polar("NACA0012", 5e5, [0], out_path=out)
    assert leftovers(out.parent) == []


def test_batch_keeps_finished_polars_and_names_the_failed_one(tmp_path):
    good = xfoil.PolarJob("NACA0012", 5e5, (0.0, 2.0), tmp_path / "good.pol")
    hung = xfoil.PolarJob("NACA4412", 1e6, tuple(float(a) for a in range(0, 15)), tmp_path / "bad.pol", timeout_s=0.01)
    with pytest.raises(xfoil.XfoilBatchError) as err:
        xfoil.run_polars([good, hung], workers=2, progress=False)
    assert "1 of 2 XFOIL polars failed" in str(err.value) and "NACA4412 at Re=1e+06" in str(err.value)
    assert [r.path for r in err.value.results] == [tmp_path / "good.pol"]
    assert (tmp_path / "good.pol").exists() and not (tmp_path / "bad.pol").exists()


def test_batch_returns_results_in_job_order(tmp_path):
    jobs = [xfoil.PolarJob(a, 5e5, (1.0,), tmp_path / f"{a}.pol") for a in ("NACA4412", "NACA0012", "NACA2412")]
    results = xfoil.run_polars(jobs, workers=2, progress=False)
    assert [r.job.airfoil for r in results] == ["NACA4412", "NACA0012", "NACA2412"]
    assert all(r.path.exists() and r.seconds > 0 for r in results)


def test_missing_executable_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("AEROROM_XFOIL", str(tmp_path / "nope"))
    with pytest.raises(xfoil.XfoilSetupError, match="XFOIL executable not found.*apt-get install xfoil"):
        xfoil.run_polar("NACA0012", 5e5, [0], out_path=tmp_path / "x.pol")


def test_shim_is_built_once_into_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("AEROROM_CACHE", str(tmp_path / "cache"))
    shim = xfoil.fpe_shim()
    assert shim.parent == tmp_path / "cache" and shim.suffix == ".so"
    built = shim.stat().st_mtime_ns
    assert xfoil.fpe_shim() == shim and shim.stat().st_mtime_ns == built
    assert leftovers(shim.parent) == [shim.name]  # no temporary files left beside it


def test_shim_build_failure_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("AEROROM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "/bin/false")
    with pytest.raises(xfoil.XfoilSetupError, match="building the XFOIL FPE shim with /bin/false failed"):
        xfoil.fpe_shim()
    assert leftovers(tmp_path / "cache") == []


def test_bad_arguments_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="unsupported airfoil 'clark-y'"):
        xfoil.run_polar("clark-y", 5e5, [0], out_path=tmp_path / "x.pol")
    with pytest.raises(ValueError, match="no angles of attack"):
        xfoil.run_polar("NACA0012", 5e5, [], out_path=tmp_path / "x.pol")
    with pytest.raises(ValueError, match="re=-1"):
        xfoil.run_polar("NACA0012", -1, [0], out_path=tmp_path / "x.pol")
    with pytest.raises(ValueError, match="re=nan"):
        xfoil.run_polar("NACA0012", float("nan"), [0], out_path=tmp_path / "x.pol")
    with pytest.raises(ValueError, match=r"angles of attack \[nan, 95\] for NACA0012 at Re=5e\+05"):
        xfoil.run_polar("NACA0012", 5e5, [0, float("nan"), 95], out_path=tmp_path / "x.pol")
    assert not (tmp_path / "x.pol").exists()


def test_timing_helpers_measure_real_runs():
    single = xfoil.time_single_point("NACA2412", 1e6, 5.0)
    per_point = xfoil.time_sweep_per_point("NACA2412", 1e6, [0, 1, 2, 3, 4, 5])
    assert 0.001 < single < 30 and 0.001 < per_point < 30


def test_failed_angles_are_exactly_those_missing_from_the_polar(tmp_path):
    alphas = [-5 + 0.5 * i for i in range(41)]
    run = xfoil.run_polar_detailed("NACA2412", 1e6, alphas, out_path=tmp_path / "p.pol")
    present = set(parse_polar(run.path)["alpha"])
    assert run.failed and not run.skipped
    assert set(run.failed) == set(alphas) - present
    assert set(run.point_seconds) == set(alphas)


def test_a_stalled_branch_is_abandoned(tmp_path):
    # XFOIL cannot solve this thin, strongly cambered section at low Re from 0 deg upwards
    run = xfoil.run_polar_detailed(
        "NACA6210", 2e5, [0, 0.5, 1.0, 1.2, 1.3], out_path=tmp_path / "p.pol", stop_after=2, timeout_s=60
    )
    assert run.failed == (0.0, 0.5) and run.skipped == (1.0, 1.2, 1.3)
    assert parse_polar(run.path).empty

"""The XFOIL runner against the real binary (small sweeps).

Broken, hanging and missing executables, bad arguments: tests/data/test_robustness.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from aerorom.data import xfoil
from aerorom.data.polars import parse_polar
from tests.helpers.xfoil import leftovers

pytestmark = pytest.mark.xfoil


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


@pytest.mark.slow
def test_rerun_is_byte_identical_to_committed_paper_polar(tmp_path):
    committed = Path(__file__).resolve().parents[2] / "data" / "raw" / "paper" / "NACA2412_Re1000000_N9.pol"
    alphas = [-5 + 0.5 * i for i in range(41)]
    fresh = xfoil.run_polar("NACA2412", 1e6, alphas, out_path=tmp_path / committed.name, iter=150)
    assert fresh.read_bytes() == committed.read_bytes()


def test_batch_returns_results_in_job_order(tmp_path):
    jobs = [xfoil.PolarJob(a, 5e5, (1.0,), tmp_path / f"{a}.pol") for a in ("NACA4412", "NACA0012", "NACA2412")]
    results = xfoil.run_polars(jobs, workers=2, progress=False)
    assert [r.job.airfoil for r in results] == ["NACA4412", "NACA0012", "NACA2412"]
    assert all(r.path.exists() and r.seconds > 0 for r in results)


def test_shim_is_built_once_into_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("AEROROM_CACHE", str(tmp_path / "cache"))
    shim = xfoil.fpe_shim()
    assert shim.parent == tmp_path / "cache" and shim.suffix == ".so"
    built = shim.stat().st_mtime_ns
    assert xfoil.fpe_shim() == shim and shim.stat().st_mtime_ns == built
    assert leftovers(shim.parent) == [shim.name]  # no temporary files left beside it


@pytest.mark.slow
def test_failed_angles_are_exactly_those_missing_from_the_polar(tmp_path):
    alphas = [-5 + 0.5 * i for i in range(41)]
    run = xfoil.run_polar_detailed("NACA2412", 1e6, alphas, out_path=tmp_path / "p.pol")
    present = set(parse_polar(run.path)["alpha"])
    assert run.failed and not run.skipped
    assert set(run.failed) == set(alphas) - present
    assert set(run.point_seconds) == set(alphas)


@pytest.mark.slow
def test_a_stalled_branch_is_abandoned(tmp_path):
    # XFOIL cannot solve this thin, strongly cambered section at low Re from 0 deg upwards
    run = xfoil.run_polar_detailed(
        "NACA6210", 2e5, [0, 0.5, 1.0, 1.2, 1.3], out_path=tmp_path / "p.pol", stop_after=2, timeout_s=60
    )
    assert run.failed == (0.0, 0.5) and run.skipped == (1.0, 1.2, 1.3)
    assert parse_polar(run.path).empty

"""Coordinate sections and plain flaps in the XFOIL runner: the keystrokes and digests of every existing job kept
byte for byte, the flap's keystrokes and checks, XFOIL's flapped geometry (hinge on the camber line, the flap
rotated rigidly about it, the rest untouched), the figure, and the flap's lift on the S1223 against the real XFOIL."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from aerorom.config import to_schema
from aerorom.data import xfoil
from aerorom.data.coordinates import read_coordinates
from aerorom.data.plots import plot_flapped_section
from aerorom.data.polars import parse_polar
from aerorom.data.spec import DatasetConfig, jobs
from aerorom.io import save_figure

REPO = Path(__file__).resolve().parents[2]

# ---------------------------------------------------------------------------------------------------------------
# existing jobs: unchanged keystrokes and digests (the committed polars' manifests hold these)

# computed on the runner before coordinate sections and flaps existed (main at 7987419)
PINNED_DIGESTS = {
    ("paper", "NACA2412_Re1000000_N9.pol"): "a56358fb50db7b72d6f08259c5d3d7cc8c6e05f434b31fd94aeaf25614f61eb0",
    ("wing", "NACA0012_Re150000_N9.pol"): "7d8ed2ebdb004170bb993067a28695f3f351b80ba3561d85d0d8904bb3b42a60",
    ("wing", "NACA1.5412_Re304000_N9.pol"): "1b48eea306a6a3ee18bb981bd7a5c6d48c54c9d59098c881efefacdcf003a214",
}
VISCOUS = ["OPER", "VPAR", "N 9", ""]
POLAR = ["ITER 150", "PACC", "polar.pol", ""]


def dataset_jobs(name: str) -> list[xfoil.PolarJob]:
    spec = to_schema(OmegaConf.load(REPO / "conf" / "dataset" / f"{name}.yaml"), DatasetConfig, "dataset")
    return jobs(spec, REPO / "data" / "raw" / name)


def test_existing_jobs_keep_their_keystrokes_and_digests():
    for (dataset, filename), digest in PINNED_DIGESTS.items():
        job = next(j for j in dataset_jobs(dataset) if j.out_path.name == filename)
        assert job.flap_deg is None and xfoil.input_digest(job) == digest
    job = xfoil.PolarJob("NACA23012", 5e5, (-2.0, 0.0, 3.5), Path("x.pol"))
    assert xfoil.input_digest(job) == "c39888c34a141c42769270bb39eae3d612766d400399e8a32124e7d214f3d456"
    start = ["PLOP", "G F", ""]
    assert xfoil.setup_commands("NACA2412", 1e6) == start + ["NACA 2412"] + VISCOUS + ["VISC 1e+06"] + POLAR
    assert xfoil.setup_commands("NACA23012", 5e5) == start + ["NACA 23012"] + VISCOUS + ["VISC 500000"] + POLAR
    loaded = start + ["LOAD foil.dat", "PANE"] + VISCOUS + ["VISC 304000"] + POLAR
    assert xfoil.setup_commands("NACA1.5412", 304000.0) == loaded
    assert xfoil.setup_commands("NACA2412", 304000.0, load=True) == loaded
    assert xfoil.polar_filename("NACA1.5412", 304000.0) == "NACA1.5412_Re304000_N9.pol"


@pytest.mark.parametrize("dataset", ["paper", "wing"])
def test_every_committed_polar_still_matches_its_jobs_input_digest(dataset):
    manifest = json.loads((REPO / "data" / "raw" / dataset / "manifest.json").read_text())
    assert {j.out_path.name: xfoil.input_digest(j) for j in dataset_jobs(dataset)} == {
        name: entry["input"] for name, entry in manifest.items()
    }


# ---------------------------------------------------------------------------------------------------------------
# coordinate sections and flaps: keystrokes, names, digests, checks


def test_a_database_section_is_loaded_from_its_checked_coordinates(tmp_path):
    assert xfoil.setup_commands("s1223", 5e5)[3:5] == ["LOAD foil.dat", "PANE"]
    text = xfoil.coordinate_file("s1223")
    rows = np.array([[float(v) for v in line.split()] for line in text.splitlines()[1:]])
    assert text.startswith("s1223\n") and np.array_equal(rows, read_coordinates("s1223"))
    assert xfoil.polar_filename("s1223", 5e5) == "s1223_Re500000_N9.pol"
    # the digest follows the coordinates, not where the file is: a copy of the same name gives the same input
    copy = tmp_path / "s1223.dat"
    copy.write_text(read_coordinates_text("s1223"))
    job = xfoil.PolarJob("s1223", 5e5, (0.0, 1.0), tmp_path / "a.pol")
    assert xfoil.input_digest(dataclasses.replace(job, airfoil=str(copy))) == xfoil.input_digest(job)
    copy.write_text(read_coordinates_text("s1223").replace(" 0.99747", " 0.99748", 1))
    assert xfoil.input_digest(dataclasses.replace(job, airfoil=str(copy))) != xfoil.input_digest(job)
    with pytest.raises(ValueError, match="'s1223' is a coordinate section: XFOIL's NACA command cannot build it"):
        xfoil.coordinate_file("s1223", load=False)


def read_coordinates_text(name: str) -> str:
    from aerorom.data.coordinates import resolve

    return resolve(name).read_text()


def test_a_flap_enters_the_keystrokes_the_file_name_and_the_digest():
    flap = ["GDES", "FLAP", "0.75", "999", "0.5", "10", "EXEC", ""]
    assert xfoil.flap_commands(10.0) == flap
    assert xfoil.setup_commands("s1223", 5e5, flap_deg=10.0)[3:13] == ["LOAD foil.dat", *flap, "PANE"]
    naca = xfoil.setup_commands("NACA2412", 1e6, flap_deg=-5.0, hinge_x=0.7)[3:13]
    assert naca == ["NACA 2412", "GDES", "FLAP", "0.7", "999", "0.5", "-5", "EXEC", "", "PANE"]
    assert xfoil.polar_filename("s1223", 5e5, flap_deg=10.0) == "s1223_F10_Re500000_N9.pol"
    assert xfoil.polar_filename("s1223", 5e5, flap_deg=-4.2, hinge_x=0.8) == "s1223_F-4.2H0.8_Re500000_N9.pol"
    job = xfoil.PolarJob("s1223", 5e5, (0.0, 1.0), Path("a.pol"))
    variants = [job] + [dataclasses.replace(job, flap_deg=d) for d in (0.0, 10.0)]
    variants.append(dataclasses.replace(job, flap_deg=10.0, hinge_x=0.8))
    assert len({xfoil.input_digest(j) for j in variants}) == 4
    # the hinge is XFOIL input only with a flap
    assert xfoil.input_digest(dataclasses.replace(job, hinge_x=0.8)) == xfoil.input_digest(job)


@pytest.mark.parametrize(
    "kwargs, problem",
    [
        ({"flap_deg": float("nan")}, r"flap_deg=nan must be finite and within \+-45 deg"),
        ({"flap_deg": 60.0}, r"flap_deg=60\.0 must be finite and within \+-45 deg"),
        ({"flap_deg": 10.0, "hinge_x": 1.0}, r"hinge_x=1\.0 must be a chord fraction strictly between 0 and 1"),
        ({"flap_deg": 10.0, "hinge_x": 0.0}, r"hinge_x=0\.0 must be a chord fraction strictly between 0 and 1"),
    ],
)
def test_bad_flaps_are_rejected_before_xfoil_runs(tmp_path, kwargs, problem):
    with pytest.raises(ValueError, match=problem):
        xfoil.run_polar("s1223", 5e5, [0.0], out_path=tmp_path / "x.pol", **kwargs)
    with pytest.raises(ValueError, match=problem):
        xfoil.input_digest(xfoil.PolarJob("s1223", 5e5, (0.0,), tmp_path / "x.pol", **kwargs))
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------------------------------------------
# XFOIL's flapped geometry


def rotate(xy: np.ndarray, hinge: tuple[float, float], flap_deg: float) -> np.ndarray:
    """Points rotated about the hinge by the deflection, positive trailing edge down (clockwise)."""
    a = math.radians(flap_deg)
    rel = xy - hinge
    return hinge + np.column_stack(
        [rel[:, 0] * math.cos(a) + rel[:, 1] * math.sin(a), -rel[:, 0] * math.sin(a) + rel[:, 1] * math.cos(a)]
    )


def distance_to_nearest(points: np.ndarray, cloud: np.ndarray) -> np.ndarray:
    return np.min(np.hypot(*(points[:, None, :] - cloud[None, :, :]).transpose(2, 0, 1)), axis=1)


@pytest.mark.xfoil
@pytest.mark.parametrize("flap_deg", [10.0, -10.0, 25.0])
def test_xfoils_flap_rotates_the_flap_about_a_hinge_on_the_camber_line(flap_deg):
    section = read_coordinates("s1223")
    geometry = xfoil.flap_geometry("s1223", flap_deg)
    hinge = np.array(geometry.hinge)
    # the hinge: halfway between the surfaces at x/c 0.75 (XFOIL's y/t = 0.5), on the camber line
    le = int(np.argmin(section[:, 0]))
    upper = np.interp(0.75, section[: le + 1, 0][::-1], section[: le + 1, 1][::-1])
    lower = np.interp(0.75, section[le:, 0], section[le:, 1])
    assert hinge[0] == 0.75 and hinge[1] == pytest.approx(0.5 * (upper + lower), abs=2e-4)
    ahead, aft = section[section[:, 0] < 0.74], section[section[:, 0] > 0.76]
    # ahead of the hinge every point is where it was; aft of it every point is rotated about the hinge
    assert distance_to_nearest(ahead, geometry.buffer).max() < 1e-6
    assert distance_to_nearest(rotate(aft, geometry.hinge, flap_deg), geometry.buffer).max() < 2e-5
    # the trailing edge turns by the deflection about the (fixed) hinge, at the same distance from it
    te_before, te_after = section[0] - hinge, geometry.buffer[0] - hinge
    turned = math.degrees(math.atan2(te_before[1], te_before[0]) - math.atan2(te_after[1], te_after[0]))
    assert turned == pytest.approx(flap_deg, abs=1e-3)
    assert np.hypot(*te_after) == pytest.approx(np.hypot(*te_before), abs=1e-5)
    assert (geometry.buffer[0, 1] < section[0, 1]) == (flap_deg > 0)  # positive: trailing edge down
    # the panels XFOIL solves on start and end at that trailing edge
    assert np.allclose(geometry.panels[[0, -1]], geometry.buffer[[0, -1]], atol=1e-6)
    assert len(geometry.panels) == 160


@pytest.mark.xfoil
def test_a_zero_flap_leaves_the_contour_as_loaded():
    geometry = xfoil.flap_geometry("s1223", 0.0)
    np.testing.assert_allclose(geometry.buffer, read_coordinates("s1223"), atol=1e-6)


@pytest.mark.xfoil
def test_the_flap_figure_shows_each_angle(tmp_path):
    geometries = [xfoil.flap_geometry("s1223", d) for d in (15.0, -5.0, 0.0)]
    fig = plot_flapped_section(geometries)
    lines = fig.axes[0].get_lines()
    assert [ln.get_label() for ln in lines[:3]] == ["flap -5 deg", "flap 0 deg", "flap 15 deg"]
    np.testing.assert_array_equal(lines[2].get_xydata(), geometries[0].buffer)
    path = save_figure(tmp_path / "s1223_flaps.png", fig)
    assert path.stat().st_size > 10_000
    with pytest.raises(ValueError, match="at least one flap geometry"):
        plot_flapped_section([])


# ---------------------------------------------------------------------------------------------------------------
# the flap's lift, real XFOIL


def thin_airfoil_flap_lift(flap_deg: float, hinge_x: float = 0.75) -> float:
    """dCL = 2 pi tau delta, tau = 1 - (theta_h - sin theta_h) / pi with cos theta_h = 2 E - 1 (E = 1 - hinge_x)."""
    theta = math.acos(2 * (1 - hinge_x) - 1)
    return 2 * math.pi * (1 - (theta - math.sin(theta)) / math.pi) * math.radians(flap_deg)


@pytest.mark.xfoil
def test_a_batch_job_carries_its_flap_to_xfoil(tmp_path):
    plain = xfoil.PolarJob("s1223", 5e5, (0.0,), tmp_path / xfoil.polar_filename("s1223", 5e5))
    flapped = dataclasses.replace(plain, flap_deg=10.0, out_path=tmp_path / xfoil.polar_filename("s1223", 5e5, 9, 10))
    results = xfoil.run_polars([plain, flapped], workers=2, progress=False)
    cl = [parse_polar(r.path)["CL"].iloc[0] for r in results]
    assert [r.path.name for r in results] == ["s1223_Re500000_N9.pol", "s1223_F10_Re500000_N9.pol"]
    assert 0.3 * thin_airfoil_flap_lift(10.0) < cl[1] - cl[0] < thin_airfoil_flap_lift(10.0)


@pytest.mark.xfoil
@pytest.mark.slow
def test_a_ten_degree_flap_raises_the_s1223s_lift_as_thin_airfoil_theory_bounds_it(tmp_path):
    alphas = [float(a) for a in range(9)]
    polars = {}
    for flap in (None, 0.0, 10.0):
        # ITER 300: with the default 150 the unflapped S1223 misses alpha 5 at Re 5e5 (1 deg steps)
        run = xfoil.run_polar_detailed(
            "s1223", 5e5, alphas, out_path=tmp_path / f"{flap}.pol", flap_deg=flap, iter=300, timeout_s=120
        )
        assert run.failed == () and run.skipped == ()
        polars[flap] = parse_polar(run.path).set_index("alpha").sort_index()
        assert list(polars[flap].index) == alphas
    assert polars[0.0].equals(polars[None])  # a zero flap is the plain section, every digit
    gain = polars[10.0]["CL"] - polars[None]["CL"]
    ideal = thin_airfoil_flap_lift(10.0)  # 0.67 (tau 0.61)
    # the viscous flap is less effective than the inviscid one, but a 25 % flap at 10 deg still adds lift
    assert 0.3 * ideal < gain.loc[0.0] < ideal
    assert (gain > 0).all()

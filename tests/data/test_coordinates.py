"""Sections from coordinate files: Selig and Lednicer parsing of the UIUC database aerosandbox ships, the same
contour from either format, normalisation, and every bad file rejected with one line naming the file and line."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from aerorom.data import coordinates
from aerorom.data.coordinates import MAX_TE_GAP, MIN_POINTS_PER_SURFACE, read_coordinates


def database_lines(name: str) -> list[str]:
    return coordinates.resolve(name).read_text().splitlines()


def selig_text(xy: np.ndarray, name: str = "test section") -> str:
    return name + "\n" + "".join(f" {x:.5f} {y: .5f}\n" for x, y in xy)


def lednicer_text(xy: np.ndarray, name: str = "test section") -> str:
    """The Lednicer file of a Selig contour: counts, upper LE -> TE, a blank line, lower LE -> TE."""
    le = int(np.argmin(xy[:, 0]))
    upper, lower = xy[: le + 1][::-1], xy[le:]
    rows = [f"{len(upper)}. {len(lower)}.", ""] + [f" {x:.5f} {y: .5f}" for x, y in upper]
    rows += [""] + [f" {x:.5f} {y: .5f}" for x, y in lower]
    return name + "\n" + "\n".join(rows) + "\n"


def write(tmp_path: Path, text: str, name: str = "bad.dat") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------------------------------------------------------
# reading real files


def test_s1223_from_the_database_is_a_selig_contour_at_unit_chord():
    xy = read_coordinates("s1223")
    lines = database_lines("s1223")
    assert lines[0].startswith("S1223") and xy.shape == (len(lines) - 1, 2)  # every point kept, none duplicated
    np.testing.assert_array_equal(xy, [[float(v) for v in line.split()] for line in lines[1:]])  # kept as read
    le = int(np.argmin(xy[:, 0]))
    assert xy[0].tolist() == xy[-1].tolist() == [1.0, 0.0]  # starts and ends at the (closed) trailing edge
    assert abs(xy[le, 0]) < 1e-4 and xy[:, 0].max() == 1.0
    assert np.all(np.diff(xy[: le + 1, 0]) <= 0) and np.all(np.diff(xy[le:, 0]) >= 0)  # TE -> LE -> TE
    # upper above lower at the same x (the S1223's lower surface is concave but never crosses the upper)
    x = np.linspace(0.01, 0.99, 50)
    upper = np.interp(x, xy[: le + 1, 0][::-1], xy[: le + 1, 1][::-1])
    lower = np.interp(x, xy[le:, 0], xy[le:, 1])
    assert np.all(upper - lower > 0) and 0.11 < np.max(upper - lower) < 0.13  # 12.1 % thick


@pytest.mark.parametrize("name", ["e423", "naca2412", "S1223", "clarky"])
def test_database_names_resolve_in_any_case_and_match_the_file_by_path(name):
    xy = read_coordinates(name)
    path = coordinates.resolve(name)
    assert path.parent == coordinates.database_dir() and path.stem.lower() == name.lower()
    np.testing.assert_array_equal(read_coordinates(path), xy)
    np.testing.assert_array_equal(read_coordinates(str(path)), xy)
    assert coordinates.section_name(name) == path.stem
    assert xy[:, 0].min() == pytest.approx(0, abs=1e-4) and xy[:, 0].max() == pytest.approx(1, abs=1e-4)


def test_lednicer_and_selig_give_the_same_contour(tmp_path):
    selig = read_coordinates("s1223")
    le = int(np.argmin(selig[:, 0]))
    ledn = write(tmp_path, lednicer_text(selig), "s1223_lednicer.dat")
    # the shared leading edge point is in both surfaces
    assert ledn.read_text().splitlines()[1] == f"{le + 1}. {len(selig) - le}."
    np.testing.assert_array_equal(read_coordinates(ledn), selig)
    # without the blank line between the surfaces the counts alone split them
    joined = write(tmp_path, ledn.read_text().replace("\n\n", "\n", 2).replace("\n\n", "\n"), "joined.dat")
    assert "\n\n" not in joined.read_text()
    np.testing.assert_array_equal(read_coordinates(joined), selig)


def test_a_scaled_shifted_clockwise_file_is_normalised_into_selig_order(tmp_path):
    xy = read_coordinates("s1223")
    le = int(np.argmin(xy[:, 0]))
    chord = xy[:, 0].max() - xy[:, 0].min()
    expected = (xy - xy[le]) / chord  # leading edge to (0, 0), x spanning [0, 1], no rotation
    moved = xy * 250.0 + [40.0, -7.5]  # a chord of 250 mm, somewhere else
    path = write(
        tmp_path, "big\n" + "".join(f"{float(x)!r} {float(y)!r}\n" for x, y in moved[::-1]), "big.dat"
    )  # clockwise
    got = read_coordinates(path)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert got[le].tolist() == [0.0, 0.0] and got[:, 0].max() == 1.0


def test_consecutive_duplicate_points_are_dropped(tmp_path):
    lines = database_lines("s1223")
    doubled = lines[:31] + [lines[30]] + lines[31:]  # line 31 twice
    np.testing.assert_array_equal(read_coordinates(write(tmp_path, "\n".join(doubled))), read_coordinates("s1223"))


# ---------------------------------------------------------------------------------------------------------------
# bad files: one line, naming the file and the line


S1223 = read_coordinates("s1223")
S1223_LE = int(np.argmin(S1223[:, 0]))  # index of the leading edge point
S1223_GAP = float(np.hypot(*(S1223[0] - S1223[-13])))  # trailing-edge gap with the last 12 lines cut [chords]


def edited(line_number: int, text: str) -> list[str]:
    lines = database_lines("s1223")
    lines[line_number - 1] = text
    return lines


@pytest.mark.parametrize(
    "lines, problem",
    [
        (edited(10, " 0.96 abc"), r"bad\.dat, line 10: expected two numbers 'x y', got '0\.96 abc'"),
        (edited(7, " 0.97 0.01 0.0"), r"bad\.dat, line 7: expected two numbers 'x y', got '0\.97 0\.01 0\.0'"),
        (edited(12, " 0.96 nan"), r"bad\.dat, line 12: non-finite coordinate '0\.96 nan'"),
        (edited(2, " inf inf"), r"bad\.dat, line 2: non-finite coordinate 'inf inf'"),  # not Lednicer counts
        (edited(1, ""), r"bad\.dat, line 1: expected the section's name, got an empty line"),
        (["S1223"], r"bad\.dat: no coordinates after the name line"),
        (
            database_lines("s1223")[:1] + database_lines("s1223")[1::10],  # every tenth point
            rf"bad\.dat: only 1\d points on the upper surface "  # a tenth of the upper surface
            rf"\(at least {MIN_POINTS_PER_SURFACE} are needed\)",
        ),
        (
            database_lines("s1223")[:-12],  # the lower surface stops short of the trailing edge
            rf"bad\.dat: trailing edge open by {S1223_GAP:.1%} of the chord between line 2 and line {len(S1223) - 11} "
            rf"\(at most {MAX_TE_GAP:.0%}\)",
        ),
        (
            edited(80, " 0.50000 -0.20000"),  # an upper-surface point pulled below the lower surface
            r"bad\.dat: the contour crosses itself: the segment from line (79 to line 80|80 to line 81) crosses "
            r"the one from line \d+ to line \d+",
        ),
    ],
    ids=["non-numeric", "three-numbers", "nan", "inf", "no-name", "no-points", "too-few", "open-te", "self-crossing"],
)
def test_bad_selig_files_get_one_line_naming_file_and_line(tmp_path, lines, problem):
    path = write(tmp_path, "\n".join(lines) + "\n")
    with pytest.raises(ValueError) as info:
        read_coordinates(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path))
    assert re.search(problem, message), message


def test_a_crossing_names_lines_on_both_surfaces(tmp_path):
    path = write(tmp_path, "\n".join(edited(80, " 0.50000 -0.20000")) + "\n")
    with pytest.raises(ValueError, match="crosses itself") as info:
        read_coordinates(path)
    numbers = [int(n) for n in re.findall(r"line (\d+)", str(info.value))]
    le_line = 2 + S1223_LE
    assert min(numbers) < le_line < max(numbers)  # the moved upper point's segment cuts the lower surface


def test_lednicer_counts_that_do_not_match_the_blocks_are_rejected(tmp_path):
    n_upper, n_lower = S1223_LE + 1, len(S1223) - S1223_LE
    text = lednicer_text(S1223).replace(f"{n_upper}. {n_lower}.", f"{n_upper + 1}. {n_lower}.")
    path = write(tmp_path, text)
    with pytest.raises(ValueError) as info:
        read_coordinates(path)
    # name, counts, blank line, the upper block from line 4, a blank line, the lower block
    assert str(info.value) == (
        f"{path}, line 2: Lednicer counts announce {n_upper + 1} upper and {n_lower} lower points, the file has "
        f"blocks of [{n_upper}, {n_lower}] points (starting at line 4, line {4 + n_upper + 1})"
    )


def test_unknown_names_and_missing_files_are_named_with_close_suggestions(tmp_path):
    with pytest.raises(ValueError, match=r"unsupported airfoil 's1223x': .*close names: .*\bs1223\b"):
        read_coordinates("s1223x")
    with pytest.raises(ValueError, match=r"unsupported airfoil 'zzqqxx'.*database_names\(\)"):
        read_coordinates("zzqqxx")
    with pytest.raises(ValueError, match=r"coordinate file .*nowhere[/\\]s1223\.dat not found"):
        read_coordinates(tmp_path / "nowhere" / "s1223.dat")


@pytest.mark.slow
def test_database_files_give_a_contour_or_one_line_naming_the_file():
    """Every tenth file of the database: read, or rejected by one of the documented checks (never a crash)."""
    names = coordinates.database_names()[::10]
    rejected = 0
    for name in names:
        path = coordinates.resolve(name)
        try:
            xy = read_coordinates(name)
        except ValueError as err:
            rejected += 1
            assert str(err).startswith(str(path)) and "\n" not in str(err)
        else:
            assert xy.shape[1] == 2 and xy[:, 0].min() == pytest.approx(0, abs=1e-4)
    assert rejected < len(names) / 2  # most of the database is usable

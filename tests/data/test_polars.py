"""parse_polar on real XFOIL output and on broken, truncated and foreign files."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from aerorom.data import xfoil
from aerorom.data.polars import POLAR_COLUMNS, PolarFormatError, parse_polar

pytestmark = pytest.mark.xfoil


@pytest.fixture(scope="module")
def real_polar(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("polar") / "NACA4412_Re300000_N9.pol"
    return xfoil.run_polar("NACA4412", 3e5, [-2, -1, 0, 1, 2, 3], out_path=out)


def write(tmp_path: Path, text: str, name: str = "broken.pol") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_real_polar_values_and_metadata(real_polar):
    polar = parse_polar(real_polar)
    assert list(polar.columns) == list(POLAR_COLUMNS)
    assert polar.attrs["airfoil"] == "NACA 4412"
    assert polar.attrs["re"] == pytest.approx(3e5) and polar.attrs["mach"] == 0
    assert polar.attrs["ncrit"] == 9 and polar.attrs["xfoil_version"] == "6.99"
    assert sorted(polar["alpha"]) == [-2, -1, 0, 1, 2, 3]
    # the values are the file's own numbers: compare one row with the text
    row = next(ln for ln in real_polar.read_text().splitlines() if ln.split()[:1] == ["1.000"])
    assert polar.set_index("alpha").loc[1.0].tolist() == [float(v) for v in row.split()[1:7]]


def test_truncated_mid_row_names_the_line(real_polar, tmp_path):
    lines = real_polar.read_text().splitlines()
    broken = write(tmp_path, "\n".join(lines[:-1] + [lines[-1][:20]]))
    with pytest.raises(PolarFormatError) as err:
        parse_polar(broken)
    assert err.value.line == len(lines) and str(broken) in str(err.value)
    assert "expected 9 values, found 2" in str(err.value)


def test_truncated_header_is_an_error(real_polar, tmp_path):
    lines = real_polar.read_text().splitlines()
    header = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["alpha"])
    with pytest.raises(PolarFormatError, match="ends before the column header"):
        parse_polar(write(tmp_path, "\n".join(lines[:header])))
    mach = next(i for i, ln in enumerate(lines) if "Mach =" in ln)
    with pytest.raises(PolarFormatError, match="no 'Mach = ... Re = ... Ncrit = ...' line"):
        parse_polar(write(tmp_path, "\n".join(lines[:mach])))


def test_corrupted_value_names_line_and_column(real_polar, tmp_path):
    lines = real_polar.read_text().splitlines()
    target = len(lines) - 2
    lines[target] = lines[target].replace(lines[target].split()[2], "0.0x1", 1)
    with pytest.raises(PolarFormatError, match=rf"line {target + 1}: column 'CD': '0.0x1' is not a number"):
        parse_polar(write(tmp_path, "\n".join(lines)))


def test_unreadable_re_line_names_the_line(real_polar, tmp_path):
    lines = real_polar.read_text().splitlines()
    mach = next(i for i, ln in enumerate(lines) if "Mach =" in ln)
    lines[mach] = " Mach =   0.000     Re =     lots     Ncrit =   9.000"
    with pytest.raises(PolarFormatError, match=rf"line {mach + 1}: cannot read Mach/Re/Ncrit"):
        parse_polar(write(tmp_path, "\n".join(lines)))


def test_overflowed_fields_become_nan(real_polar, tmp_path):
    lines = real_polar.read_text().splitlines()
    fields = lines[-1].split()
    fields[4] = "********"
    lines[-1] = "  " + "  ".join(fields)
    polar = parse_polar(write(tmp_path, "\n".join(lines)))
    assert math.isnan(polar["CM"].iloc[-1]) and not polar["CL"].isna().any()


def test_older_xfoil_layout_without_itr_columns(real_polar, tmp_path):
    lines = real_polar.read_text().splitlines()
    header = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["alpha"])
    older = lines[:header] + [" ".join(lines[header].split()[:7]), lines[header + 1][:58]]
    older += ["  ".join(ln.split()[:7]) for ln in lines[header + 2 :]]
    polar = parse_polar(write(tmp_path, "\n".join(older)))
    assert len(polar) == 6 and list(polar.columns) == list(POLAR_COLUMNS)


def test_header_only_polar_has_no_rows(real_polar, tmp_path):
    lines = real_polar.read_text().splitlines()
    header = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["alpha"])
    polar = parse_polar(write(tmp_path, "\n".join(lines[: header + 2]) + "\n"))
    assert polar.empty and polar.attrs["re"] == pytest.approx(3e5)


@pytest.mark.parametrize(
    "text, problem",
    [
        ("", "file is empty"),
        ("\n\n", "file is empty"),
        ("x y\n1 2\n", "not an XFOIL polar file"),
    ],
)
def test_foreign_files_are_rejected(tmp_path, text, problem):
    with pytest.raises(PolarFormatError, match=problem):
        parse_polar(write(tmp_path, text))


def test_binary_file_is_rejected(tmp_path):
    path = tmp_path / "image.pol"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(PolarFormatError, match="not a text file"):
        parse_polar(path)

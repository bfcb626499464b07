"""parse_polar on real XFOIL output (the ``real_polar`` fixture: tests/data/conftest.py).

Broken, truncated and foreign files: tests/data/test_robustness.py."""

from __future__ import annotations

import pytest

from aerorom.data.polars import POLAR_COLUMNS, parse_polar
from tests.helpers.xfoil import write

pytestmark = pytest.mark.xfoil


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

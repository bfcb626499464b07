"""Robustness of the data layer: malformed, truncated and foreign polar files, XFOIL crashing or hanging, bad NACA
codes and dataset specs, and generation killed midway (a real aerorom-data process), with the real XFOIL binary
(shell stand-ins only for an XFOIL that fails).

Issue 12 case -> test (module), for data files:

- Malformed or truncated polar files name the file, line and column -> test_truncated_mid_row_names_the_line,
    test_truncated_header_is_an_error, test_corrupted_value_names_line_and_column,
    test_unreadable_re_line_names_the_line, test_overflowed_fields_become_nan, test_foreign_files_are_rejected,
    test_binary_file_is_rejected (here)
- A bad raw file met by the pipeline names the file, line and the fix
    -> test_truncated_existing_raw_file_names_file_line_and_the_fix, test_stale_raw_file_is_refused_unless_overwrite,
       test_corrupt_manifest_names_the_file (here); missing inputs: test_prepare_without_raw_data_says_what_to_run,
       test_tolerated_xfoil_failures_are_reported_as_missing_polars (tests/apps/test_data_apps.py)
- XFOIL crash or hang names the airfoil and Re and leaves no output -> test_hung_xfoil_is_killed_and_leaves_nothing,
    test_crashing_xfoil_reports_airfoil_and_re, test_crash_after_partial_polar_leaves_no_output,
    test_batch_keeps_finished_polars_and_names_the_failed_one, test_missing_executable_is_a_clear_error,
    test_shim_build_failure_is_a_clear_error (here); on a Dask cluster:
    test_dask_engine_reports_failed_polars_like_the_thread_pool, test_unreachable_scheduler_is_a_one_line_setup_error
    (tests/data/test_distributed.py)
- Bad NACA / spec input -> test_bad_arguments_are_rejected, test_bad_naca_codes, test_off_grid_parameters_have_no_code,
    test_bad_fractional_labels, test_schema_rejects_bad_values, test_schema_rejects_unknown_and_mistyped_keys (here);
    test_bad_wing_spec_values_name_the_key, test_held_out_cambers_need_a_section (tests/data/test_sections.py),
    test_schema_rejects_bad_val_re (tests/data/test_splits.py), test_engine_config_is_checked
    (tests/data/test_distributed.py), test_bad_dataset_config_names_the_key (tests/apps/test_data_apps.py)
- Atomic writes: a kill during generation leaves no partial polar and no stray temporary file
    -> test_a_killed_generation_leaves_only_whole_polars_and_the_rerun_completes (a real process, kill -9) (here);
       test_hung_xfoil_is_killed_and_leaves_nothing, test_crash_after_partial_polar_leaves_no_output (here)
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import time
from pathlib import Path

import pytest

from aerorom.apps import data as data_app
from aerorom.apps import prepare as prepare_app
from aerorom.config import ConfigError, to_schema
from aerorom.data import xfoil
from aerorom.data.naca import naca4_code, naca4_params
from aerorom.data.polars import PolarFormatError, parse_polar
from aerorom.data.spec import DatasetConfig
from tests.helpers.processes import BIN, cli, spawn, wait_until
from tests.helpers.xfoil import HANGS_ON_ALFA, NEVER_WRITES, fake_xfoil, leftovers, write

pytestmark = pytest.mark.xfoil
REPO = Path(__file__).resolve().parents[2]


# ------------------------------------------------------------------------------------------------ polar files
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


# ------------------------------------------------------------------------------------ XFOIL crashing, hanging
@pytest.mark.slow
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


def test_missing_executable_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("AEROROM_XFOIL", str(tmp_path / "nope"))
    with pytest.raises(xfoil.XfoilSetupError, match="XFOIL executable not found.*apt-get install xfoil"):
        xfoil.run_polar("NACA0012", 5e5, [0], out_path=tmp_path / "x.pol")


def test_shim_build_failure_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("AEROROM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "/bin/false")
    with pytest.raises(xfoil.XfoilSetupError, match="building the XFOIL FPE shim with /bin/false failed"):
        xfoil.fpe_shim()
    assert leftovers(tmp_path / "cache") == []


# ----------------------------------------------------------------------------------- NACA codes, dataset specs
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


@pytest.mark.parametrize(
    "code, problem",
    [
        ("NACA241", "not a NACA 4-digit"),
        ("NACA2400", "zero thickness"),
        ("NACA2012", "both zero or both non-zero"),
        ("2412x", "not a NACA"),
    ],
)
def test_bad_naca_codes(code, problem):
    with pytest.raises(ValueError, match=problem):
        naca4_params(code)


@pytest.mark.parametrize(
    "args, problem",
    [
        ((0.025, 0.4, 0.12), "camber=0.025"),
        ((0.02, 0.45, 0.12), "camber_pos=0.45"),
        ((0.02, 0.0, 0.12), "non-zero camber_pos"),
        ((0.02, 0.4, float("nan")), "thickness=nan"),
    ],
)
def test_off_grid_parameters_have_no_code(args, problem):
    with pytest.raises(ValueError, match=problem):
        naca4_code(*args)


@pytest.mark.parametrize("label, problem", [("NACA1.5.412", "not a NACA"), ("NACA1.5012", "both zero")])
def test_bad_fractional_labels(label, problem):
    with pytest.raises(ValueError, match=problem):
        naca4_params(label)


@pytest.mark.parametrize(
    "override, key",
    [
        ({"alpha_step": 0.0}, "alpha_step"),
        ({"alpha_step": 0.3}, "does not divide"),
        ({"test_re": [2e6]}, "test_re"),
        ({"test_re": [3e5, 1e6]}, "at least one training Re"),
        ({"airfoils": ["NACA24"]}, "dataset.airfoils"),
        ({"re": [3e5, 3e5]}, "repeated"),
        ({"ncrit": -1.0}, "ncrit"),
        ({"val_fraction": 1.0}, "val_fraction"),
        ({"name": "../x"}, "plain file name"),
        ({"family": {"camber": [0.0, 0.2]}}, "family.camber"),
    ],
)
def test_schema_rejects_bad_values(override, key):
    base = {"name": "t", "airfoils": ["NACA2412"], "re": [3e5, 1e6], "test_re": [1e6]}
    with pytest.raises(ConfigError, match=key):
        to_schema({**base, **override}, DatasetConfig, "dataset")


def test_schema_rejects_unknown_and_mistyped_keys():
    base = {"name": "t", "airfoils": ["NACA2412"], "re": [3e5, 1e6], "test_re": [1e6]}
    with pytest.raises(ConfigError, match="alpha_stepp"):
        to_schema({**base, "alpha_stepp": 1.0}, DatasetConfig, "dataset")
    with pytest.raises(ConfigError, match="workers"):
        to_schema({**base, "workers": "many"}, DatasetConfig, "dataset")


# ------------------------------------------------------------------------------- the pipeline's raw files, kills
@pytest.mark.slow
def test_an_edited_raw_file_is_refused_by_prepare_and_regenerated_by_data(make_cfg, tmp_path):
    cfg = make_cfg("dataset=tiny", "dataset.airfoils=[NACA0012]", "dataset.re=[5e5,1e6]")
    data_app.main(cfg)
    stale = tmp_path / "data" / "raw" / "tiny" / "NACA0012_Re500000_N9.pol"
    original = stale.read_bytes()
    stale.write_text(stale.read_text().replace("0.500 e 6", "0.300 e 6"))
    with pytest.raises(ValueError, match=rf"{stale.name}: differs from the polar XFOIL wrote.*run `aerorom-data`"):
        prepare_app.main(cfg)
    assert data_app.main(cfg)["polars_run"] == 1  # only the edited one
    assert stale.read_bytes() == original  # XFOIL is deterministic: the same polar again
    assert prepare_app.main(cfg)["polars"] == 2


@pytest.mark.slow
def test_truncated_existing_raw_file_is_regenerated_and_refused_before(make_cfg, tmp_path):
    cfg = make_cfg("dataset=tiny", "dataset.airfoils=[NACA0012]", "dataset.re=[5e5,1e6]")
    data_app.main(cfg)
    raw = tmp_path / "data" / "raw" / "tiny" / "NACA0012_Re1000000_N9.pol"
    lines = raw.read_text().splitlines()
    raw.write_text("\n".join(lines[:-1] + [lines[-1][:25]]))
    with pytest.raises(ValueError, match=rf"{raw.name}: differs from the polar XFOIL wrote"):
        prepare_app.main(cfg)
    assert data_app.main(cfg)["polars_run"] == 1 and len(parse_polar(raw)) == len(lines) - 12  # header: 12 lines


@pytest.mark.slow
def test_a_polar_cut_at_a_row_boundary_is_never_booked_as_not_converged(make_cfg, tmp_path):
    """The issue's case: the last 10 rows of a committed paper polar dropped (in a copy of data/raw). The file still
    parses; only the manifest's file digest tells it from a polar whose last angles did not converge."""
    raw_copy = tmp_path / "raw"
    shutil.copytree(REPO / "data" / "raw", raw_copy)
    cut = raw_copy / "paper" / "NACA2412_Re500000_N9.pol"
    original = cut.read_bytes()
    cut.write_text("\n".join(cut.read_text().splitlines()[:-10]) + "\n")
    assert len(parse_polar(cut)) == len(parse_polar(REPO / "data" / "raw" / "paper" / cut.name)) - 10

    args = [f"paths.root={tmp_path}", f"paths.raw_dir={raw_copy}", "tracking=none", f"hydra.run.dir={tmp_path}/run"]
    done = cli("prepare", *args, "dataset=paper", cwd=tmp_path)
    assert done.returncode == 1 and not (tmp_path / "data" / "processed").exists()
    assert done.stderr.splitlines()[0] == (
        f"aerorom-prepare: error: {cut}: differs from the polar XFOIL wrote (digest in manifest.json): truncated "
        f"or edited; run `aerorom-data` for dataset 'paper' to regenerate it"
    )
    regenerated = data_app.main(make_cfg("dataset=paper", f"paths.raw_dir={raw_copy}"))
    assert (regenerated["polars_run"], regenerated["polars_skipped"]) == (1, 15)
    assert cut.read_bytes() == original
    prepared = prepare_app.main(make_cfg("dataset=paper", f"paths.raw_dir={raw_copy}"))
    committed = json.loads((REPO / "metrics" / "prepare" / "paper.json").read_text())
    assert prepared == committed  # every point back, none booked as not converged


def test_corrupt_manifest_names_the_file(make_cfg, tmp_path):
    raw = tmp_path / "data" / "raw" / "tiny"
    raw.mkdir(parents=True)
    (raw / "manifest.json").write_text('{"a.pol": "x",\n')
    with pytest.raises(ValueError, match=r"manifest.json, line 2: not valid JSON"):
        data_app.main(make_cfg("dataset=tiny"))
    (raw / "manifest.json").write_text('{"a.pol": "x"}\n')  # the old format (input digests only)
    with pytest.raises(ValueError, match=r"manifest.json: expected a JSON object .*delete it"):
        data_app.main(make_cfg("dataset=tiny"))


@pytest.mark.slow
def test_a_killed_generation_leaves_only_whole_polars_and_the_rerun_completes(tmp_path):
    """aerorom-data in its own process group (it and its XFOIL processes), killed with SIGKILL after its first polar;
    then the same command again."""
    args = [
        f"paths.root={tmp_path}",
        "tracking=none",
        "dataset=tiny",
        "dataset.alpha_step=1.0",  # 11 angles a polar: seconds of XFOIL left after the first polar
        f"hydra.run.dir={tmp_path}/outputs",
    ]
    raw = tmp_path / "data" / "raw" / "tiny"
    proc = spawn([str(BIN / "aerorom-data"), *args, "dataset.workers=1"], tmp_path, start_new_session=True)
    try:
        wait_until(lambda: list(raw.glob("*.pol")) or proc.poll() is not None, "no polar was written", poll=0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    kept = leftovers(raw)
    assert 1 <= len(kept) < 4 and all(name.endswith("_N9.pol") for name in kept), kept  # no temporary file
    for name in kept:  # each whole: it parses, for the airfoil and Re its name says
        polar = parse_polar(raw / name)
        assert polar.attrs["airfoil"].replace(" ", "") == name.split("_")[0] and len(polar) > 5

    done = cli("data", *args, "dataset.workers=2", cwd=tmp_path)  # workers is no XFOIL input: the same polars
    assert done.returncode == 0, done.stderr[-2000:]
    assert len(list(raw.glob("*.pol"))) == 4 and leftovers(raw)[-1] == "manifest.json"
    assert all(len(parse_polar(p)) > 5 for p in raw.glob("*.pol"))

"""aerorom-data and aerorom-prepare on the `tiny` dataset: real Hydra config, real XFOIL, real MLflow SQLite.

Stale, truncated and corrupt raw files, and generation killed midway: tests/data/test_robustness.py."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from mlflow.tracking import MlflowClient

from aerorom.apps import data as data_app
from aerorom.apps import prepare as prepare_app
from aerorom.config import ConfigError, to_schema
from aerorom.data.prepare import clean_all
from aerorom.data.spec import DatasetConfig
from aerorom.data.tables import COLUMNS
from aerorom.data.xfoil import XfoilBatchError
from aerorom.workflow.metrics_files import read_metrics

pytestmark = pytest.mark.xfoil
REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_tiny_pipeline_end_to_end(make_cfg, tmp_path, capsys):
    cfg = make_cfg("dataset=tiny")
    generated = data_app.main(cfg)
    assert "dataset 'tiny': 4 polars, 24 points; estimated XFOIL cost" in capsys.readouterr().out
    assert generated["polars_run"] == 4 and generated["xfoil_seconds_per_point"] > 0
    raw = sorted(p.name for p in (tmp_path / "data" / "raw" / "tiny").iterdir())
    assert raw == [
        "NACA0012_Re1000000_N9.pol",
        "NACA0012_Re500000_N9.pol",
        "NACA2412_Re1000000_N9.pol",
        "NACA2412_Re500000_N9.pol",
        "manifest.json",
    ]
    assert read_metrics(tmp_path / "metrics" / "data" / "tiny.json") == pytest.approx(generated)

    prepared = prepare_app.main(cfg)
    out = tmp_path / "data" / "processed" / "tiny"
    tables = {name: pd.read_csv(out / f"{name}.csv") for name in ("all", "train", "val", "test")}
    assert list(tables["all"].columns) == COLUMNS
    assert set(tables["test"]["re"]) == {1e6} and 1e6 not in set(tables["train"]["re"]) | set(tables["val"]["re"])
    # 2 training polars: one whole polar is held out as val, the other trains
    assert tables["val"].groupby(["airfoil", "re"]).ngroups == 1
    assert tables["train"].groupby(["airfoil", "re"]).ngroups == 1
    assert sum(len(tables[s]) for s in ("train", "val", "test")) == (~tables["all"]["outlier"]).sum()
    row = tables["all"].query("airfoil == 'NACA2412'").iloc[0]
    assert (row["camber"], row["camber_pos"], row["thickness"]) == (0.02, 0.4, 0.12)
    report = pd.read_csv(out / "cleaning_report.csv")
    assert len(report) == 4 and (report["requested"] == 6).all()
    assert (
        report["kept"]
        + report["outlier"]
        + report["not_converged"]
        + report[["nan", "duplicate", "nonpositive_cd"]].sum(axis=1)
        == report["requested"]
    ).all()
    assert json.loads((tmp_path / "metrics" / "prepare" / "tiny.json").read_text()) == prepared
    assert (tmp_path / "reports" / "figures" / "prepare_tiny_polars.png").stat().st_size > 10_000

    # rerun: existing polars are kept, processed files are byte-identical
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert data_app.main(cfg)["polars_run"] == 0
    prepare_app.main(cfg)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_prepare_without_raw_data_says_what_to_run(make_cfg):
    with pytest.raises(
        FileNotFoundError, match="4 raw polar\\(s\\) missing.*run `aerorom-data` for dataset 'tiny' first"
    ):
        prepare_app.main(make_cfg("dataset=tiny"))


def test_bad_dataset_config_names_the_key(make_cfg):
    with pytest.raises(ConfigError, match="dataset.*alpha_step"):
        data_app.main(make_cfg("dataset=tiny", "dataset.alpha_step=-1"))


def test_committed_paper_data_is_what_prepare_makes_of_the_committed_raw(make_cfg, tmp_path):
    cfg = make_cfg("dataset=paper")
    spec = to_schema(cfg.dataset, DatasetConfig, "dataset")
    result = clean_all(spec, REPO / "data" / "raw" / "paper", seed=int(cfg.seed))
    committed = REPO / "data" / "processed" / "paper"
    for name, table in result.tables.items():
        pd.testing.assert_frame_equal(table, pd.read_csv(committed / f"{name}.csv"), check_dtype=False)
    assert len(result.tables["test"]) >= 150 and set(result.tables["test"]["re"]) == {1e6}
    assert 450 <= len(result.tables["train"]) + len(result.tables["val"]) <= 492


@pytest.mark.slow
def test_cli_logs_to_real_mlflow(tmp_path, empty_store):
    """The console script as users run it, tracking into a SQLite MLflow store under tmp."""
    env = {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI", "AEROROM_XFOIL")}
    args = [
        "dataset=tiny",
        "dataset.airfoils=[NACA2412]",
        f"paths.root={tmp_path}",
        "tracking=mlflow",
        f"hydra.run.dir={tmp_path}/outputs",
    ]
    for app in ("aerorom-data", "aerorom-prepare"):
        exe = Path(sys.executable).parent / app
        done = subprocess.run([str(exe), *args], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-3000:]
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path}/mlflow.db")
    runs = client.search_runs([e.experiment_id for e in client.search_experiments()])
    by_stage = {r.data.tags["stage"]: r for r in runs}
    assert set(by_stage) == {"data", "prepare"}
    assert by_stage["data"].data.metrics["polars_run"] == 2
    assert by_stage["prepare"].data.metrics["points_test"] > 0
    assert by_stage["prepare"].data.params["dataset.name"] == "tiny"


@pytest.mark.slow
def test_tolerated_xfoil_failures_are_reported_as_missing_polars(make_cfg, tmp_path, monkeypatch):
    base = ["dataset=tiny", "dataset.re=[5e5,1e6]"]
    data_app.main(make_cfg(*base, "dataset.airfoils=[NACA0012]"))  # real XFOIL: these two polars exist
    crash = tmp_path / "bin" / "xfoil"
    crash.parent.mkdir()
    crash.write_text("#!/bin/sh\nkill -SEGV $$\n")
    crash.chmod(0o755)
    monkeypatch.setenv("AEROROM_XFOIL", str(crash))
    wider = [*base, "dataset.airfoils=[NACA0012,NACA2412]"]
    with pytest.raises(XfoilBatchError, match="(?s)2 of 2 XFOIL polars failed.*NACA2412 at Re=5e\\+05.*SIGSEGV"):
        data_app.main(make_cfg(*wider, "dataset.max_failed_polars=1"))
    metrics = data_app.main(make_cfg(*wider, "dataset.max_failed_polars=2"))
    assert (metrics["polars_failed"], metrics["polars_skipped"], metrics["polars_run"]) == (2, 2, 0)

    prepare_app.main(make_cfg(*wider, "dataset.max_failed_polars=2"))
    out = tmp_path / "data" / "processed" / "tiny"
    report = pd.read_csv(out / "cleaning_report.csv").set_index(["airfoil", "re"])
    assert report.loc[("NACA2412", 5e5), "split"] == "missing"
    assert report.loc[("NACA2412", 5e5), "not_converged"] == 6 and report.loc[("NACA2412", 1e6), "kept"] == 0
    assert set(pd.read_csv(out / "all.csv")["airfoil"]) == {"NACA0012"}
    with pytest.raises(FileNotFoundError, match="2 raw polar\\(s\\) missing.*NACA2412_Re500000_N9.pol"):
        prepare_app.main(make_cfg(*wider))


@pytest.mark.slow
def test_changed_xfoil_input_reruns_and_dropped_polars_are_removed(make_cfg, tmp_path):
    base = ["dataset=tiny", "dataset.airfoils=[NACA0012]", "dataset.re=[5e5,1e6]"]
    raw = tmp_path / "data" / "raw" / "tiny"
    assert data_app.main(make_cfg(*base))["polars_run"] == 2
    record = json.loads((raw / "manifest.json").read_text())
    assert sorted(record) == ["NACA0012_Re1000000_N9.pol", "NACA0012_Re500000_N9.pol"]
    assert data_app.main(make_cfg(*base))["polars_run"] == 0
    assert data_app.main(make_cfg(*base, "dataset.xfoil_iter=120"))["polars_run"] == 2  # new XFOIL input
    assert json.loads((raw / "manifest.json").read_text()) != record
    assert data_app.main(make_cfg(*base, "dataset.xfoil_iter=120", "dataset.overwrite=true"))["polars_run"] == 2

    shrunk = data_app.main(
        make_cfg(
            "dataset=tiny",
            "dataset.airfoils=[NACA0012]",
            "dataset.re=[1e6,2e6]",
            "dataset.test_re=[2e6]",
            "dataset.xfoil_iter=120",
        )
    )
    assert (shrunk["polars_run"], shrunk["polars_skipped"]) == (1, 1)
    assert sorted(p.name for p in raw.glob("*.pol")) == ["NACA0012_Re1000000_N9.pol", "NACA0012_Re2000000_N9.pol"]

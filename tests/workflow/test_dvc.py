"""dvc.yaml read by real DVC: every stage's deps exist or are produced upstream, params files and keys exist,
metrics land where the apps write them and where the report reads them, and the report depends on every lap."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from dvc.repo import Repo

# its module fixtures are built once: its tests stay on one xdist worker (scripts/test.sh: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("dvc")

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def stages():
    with Repo(str(REPO)) as repo:
        return {stage.name: stage for stage in repo.index.stages}


def _is_params(dep) -> bool:
    return type(dep).__name__ == "ParamsDependency"


@pytest.mark.slow
def test_every_dependency_exists_or_is_produced_by_another_stage(stages):
    produced = {str(Path(o.def_path)) for s in stages.values() for o in s.outs}
    for name, stage in stages.items():
        for dep in stage.deps:
            path = Path(dep.def_path)
            upstream = any(
                str(path) == p or str(path).startswith(p + "/") or p.startswith(str(path) + "/") for p in produced
            )
            assert (REPO / path).exists() or upstream, f"{name}: dependency {path} neither exists nor is produced"


@pytest.mark.slow
def test_params_files_and_keys_exist(stages):
    for name, stage in stages.items():
        for dep in filter(_is_params, stage.deps):
            path = REPO / dep.def_path
            assert path.is_file(), f"{name}: params file {dep.def_path} is missing"
            content = yaml.safe_load(path.read_text()) or {}
            for key in dep.params:
                assert key in content, f"{name}: param {key} not in {dep.def_path}"


def test_stage_metrics_are_where_the_report_reads_them(stages):
    metrics = {str(o.def_path) for s in stages.values() for o in s.outs if o.metric}
    variants = {n.split("@")[1] for n in stages if n.startswith("evaluate@")}
    circuits = ["Sakhir", "Catalunya", "Montreal", "Budapest", "Spielberg"]
    # a simulate@<experiment> stage drives the sprint and every circuit in one process (a multirun over lap=...)
    laps = {(n.split("@")[1], c): n for n in stages if n.startswith("simulate@") for c in ["sprint", *circuits]}
    assert variants == {"physics", "iteration1", "iteration2", "tuned", "wing"}
    assert {n.split("@")[1] for n in stages if n.startswith("train@")} == variants  # each trained, then evaluated
    assert "metrics/train/wing.json" in metrics
    assert {f"metrics/evaluate/{v}.json" for v in variants} <= metrics
    assert len(laps) >= 6 * 6
    for (experiment, track), name in laps.items():
        assert f"metrics/simulate/{experiment}/{track}.json" in metrics
        published = f"publish.metrics_file=metrics/simulate/{experiment}/{track}.json"
        multirun = f"publish.metrics_file=metrics/simulate/{experiment}/${{track.name}}.json"
        swept = multirun in stages[name].cmd and track in stages[name].cmd.split(" lap=")[1].split()[0].split(",")
        assert published in stages[name].cmd or swept, name
    assert all(not o.use_cache for s in stages.values() for o in s.outs if o.metric)  # metrics go to git


def test_committed_data_outputs_are_not_cached(stages):
    outs = {str(o.def_path): o for s in (stages["data"], stages["prepare"]) for o in s.outs}
    assert not outs["data/raw/paper"].use_cache and not outs["data/processed/paper"].use_cache


@pytest.mark.slow
def test_report_depends_on_every_evaluation_and_lap():
    dot = subprocess.run(
        [str(Path(sys.executable).parent / "dvc"), "dag", "--dot", "report"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    with Repo(str(REPO)) as repo:
        names = [s.name for s in repo.index.stages]
    for name in names:
        assert f'"{name}"' in dot, f"report does not depend on {name}"


def test_the_lock_file_records_only_the_pipelines_stages(stages):
    # DVC keeps the entry of a renamed or removed stage, and re-reads the whole lock file around every stage it
    # runs: 36 stale entries (two thirds of the file) cost each stage ~4 s of YAML parsing
    locked = yaml.safe_load((REPO / "dvc.lock").read_text())["stages"]
    stale = sorted(set(locked) - set(stages))
    assert not stale, f"dvc.lock holds entries of stages dvc.yaml no longer has: {stale}"

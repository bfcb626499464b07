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


def test_every_training_stage_reruns_when_a_model_config_its_model_inherits_changes(stages):
    """A model config's ``defaults`` chain (wing <- iteration2 <- iteration1) is in its training stage's params, and
    no other model config is: the flapped section's model does not re-train when the wing model's config changes."""

    def chain(name: str) -> set[str]:
        raw = yaml.safe_load((REPO / "conf" / "model" / f"{name}.yaml").read_text())
        parents = [d for d in raw.get("defaults", []) if d != "_self_"]
        return {f"conf/model/{name}.yaml"}.union(*(chain(p) for p in parents))

    for name, stage in stages.items():
        if not (name.startswith("train@") or name == "train_section"):
            continue
        model = name.split("@")[1] if "@" in name else "s1223"
        params = {str(d.def_path) for d in filter(_is_params, stage.deps) if str(d.def_path).startswith("conf/model/")}
        assert params == chain(model), name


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


AA2026 = ["aa2026_fixed", "aa2026_drs", "aa2026_two_mode", "aa2026_partial", "aa2026_predictive", "aa2026_oracle"]
CIRCUITS = ["Sakhir", "Catalunya", "Montreal", "Budapest", "Spielberg"]


def test_the_2026_stage_drives_its_six_experiments_on_the_five_circuits_into_their_mlflow_experiment(stages):
    """simulate_2026 as simulate_section: one multirun of the aa2026 experiments over the circuits, each lap's
    files in its experiment's folders (the stage's outs), what the laps read as deps and params; its runs (the
    multirun's parent and so every lap) in active_aero_2026; compare_2026 tables them and the report reads that."""
    stage, section = stages["simulate_2026"], stages["simulate_section"]
    args = stage.cmd.split()
    assert "--multirun" in args and f"experiment={','.join(AA2026)}" in args and f"lap={','.join(CIRCUITS)}" in args
    assert "tracking.sweep_experiment_name=active_aero_2026" in args and "sim.compare_fixed=false" in args
    published = [a for a in section.cmd.split() if a.startswith("'publish.")]
    assert published and all(a in args for a in published)  # metrics, trace and plots where the section's go
    deps = {str(d.def_path) for d in stage.deps if not _is_params(d)}
    racelines = {f"../shared/tracks/racelines/{c}.csv" for c in CIRCUITS}
    code = {"conf/lap", "src/aerorom/simulation", "src/aerorom/rom", "src/aerorom/apps/simulate.py"}
    assert {"models/s1223", "data/processed/section", *racelines, *code} <= deps
    params = {str(d.def_path) for d in stage.deps if _is_params(d)}
    controllers = ("fixed", "drs", "two_mode", "objective", "predictive", "oracle")
    own = {"conf/wing/s1223.yaml", "conf/vehicle/f1_2026.yaml", *(f"conf/experiment/{e}.yaml" for e in AA2026)}
    assert own | {f"conf/controller/{c}.yaml" for c in controllers} <= params
    section_params = {str(d.def_path) for d in section.deps if _is_params(d)}
    # every config the section's laps read (car, track, solver, aero), its own experiments' apart
    assert {p for p in section_params - params if not p.startswith("conf/experiment/s1223_")} == set()
    outs = {str(o.def_path): o for o in stage.outs}
    for experiment in AA2026:
        assert not outs[f"metrics/simulate/{experiment}"].use_cache  # metrics in git, as the section's
        assert {f"reports/traces/{experiment}", f"reports/figures/simulate/{experiment}"} <= set(outs)
    table = stages["compare_2026"]
    assert {f"metrics/simulate/{e}" for e in AA2026} <= {str(d.def_path) for d in table.deps}
    assert "compare.out_dir=reports/lap_compare_2026" in table.cmd and "metrics/compare/2026.json" in table.cmd
    assert all(f":{e}" in table.cmd for e in AA2026)
    assert {"reports/lap_compare_2026", "metrics/compare/2026.json"} <= {str(d.def_path) for d in stages["report"].deps}

"""Every config group option and every experiment composes (Hydra compose API) and passes its typed schema;
dvc.yaml agrees with the experiment configs. Bad values and keys: tests/apps/test_robustness.py."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir

from aerorom.apps import conf_dir
from aerorom.config import validate
from aerorom.data.spec import DatasetConfig
from aerorom.rom.config import ModelConfig
from aerorom.rom.evaluation import EvaluateConfig
from aerorom.simulation.experiment import SCHEMAS as SIM_SCHEMAS
from aerorom.workflow.tracking.config import TrackingConfig
from tests.helpers.processes import ROM_SEARCH_SPACE

CONF = Path(conf_dir())
REPO = CONF.parent
SCHEMAS = {
    "dataset": DatasetConfig,
    "model": ModelConfig,
    "evaluate": EvaluateConfig,
    "tracking": TrackingConfig,
    **SIM_SCHEMAS,
}
GROUPS = ["dataset", "model", "track", "vehicle", "controller", "aero", "sim", "tracking", "wing"]
# what the issue asks of each experiment: (model variant, controller kind, iteration tag)
EXPERIMENTS = {
    "iteration1": ("iteration1", "curvature", "1"),
    "iteration2": ("iteration2", "curvature", "2"),
    "iteration3": ("iteration2", "objective", "3"),
    "iteration4": ("wing", "predictive", "4"),
    "fixed": (None, "fixed", "baseline"),
    "drs": (None, "drs", "baseline"),
    # the flapped S1223 rear wing (conf/wing/s1223.yaml): the four laps of issue 26
    "s1223_fixed": ("s1223", "fixed", "s1223"),
    "s1223_drs": ("s1223", "drs", "s1223"),
    "s1223_predictive": ("s1223", "predictive", "s1223"),
    "s1223_oracle": ("s1223", "oracle", "s1223"),
    # the 2026 car (vehicle=f1_2026: flapped S1223 front and rear wings): the six laps of issue 27
    "aa2026_fixed": ("s1223", "fixed", "2026"),
    "aa2026_drs": ("s1223", "drs", "2026"),
    "aa2026_two_mode": ("s1223", "two_mode", "2026"),
    "aa2026_partial": ("s1223", "two_mode", "2026"),
    "aa2026_predictive": ("s1223", "predictive", "2026"),
    "aa2026_oracle": ("s1223", "oracle", "2026"),
}
# the MLflow experiment an experiment's stage runs and sweeps go to, where it is not the common one
TRACKING = {name: "active_aero_2026" for name in EXPERIMENTS if name.startswith("aa2026_")}


# options that need one value from the user to be complete
REQUIRED_EXTRA = {("track", "csv"): [f"track.path={REPO.parent / 'shared' / 'tracks' / 'racelines' / 'Spielberg.csv'}"]}


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def make(*overrides: str, hydra_cfg: bool = False):
    with initialize_config_dir(config_dir=str(CONF)):
        return compose("config", overrides=list(overrides), return_hydra_config=hydra_cfg)


@pytest.mark.parametrize("group,option", [(g, o) for g in GROUPS for o in options(g)])
def test_every_group_option_composes_and_validates(group, option, tmp_path):
    cfg = make(f"{group}={option}", f"paths.root={tmp_path}", *REQUIRED_EXTRA.get((group, option), []))
    checked = validate(cfg, SCHEMAS)
    assert set(checked) == set(SCHEMAS)


@pytest.mark.parametrize("experiment", sorted(EXPERIMENTS))
def test_every_experiment_composes_to_what_the_issue_asks(experiment, tmp_path):
    assert experiment in options("experiment")
    cfg = make(f"experiment={experiment}", f"paths.root={tmp_path}")
    validate(cfg, SCHEMAS)
    model, controller, iteration = EXPERIMENTS[experiment]
    assert cfg.experiment_name == experiment and str(cfg.iteration) == iteration
    assert cfg.controller.kind == controller
    if model is not None:
        assert cfg.model.name == model
    # every stage run goes to one MLflow experiment (the 2026 car's: its own); the study experiment is what tells
    # iterations apart (tags)
    tracking = (TRACKING.get(experiment, "aerorom"), TRACKING.get(experiment, "aerorom-sweeps"))
    names = (cfg.tracking.experiment_name, cfg.tracking.sweep_experiment_name)
    assert names == tracking, f"{experiment}: tracking.experiment_name, .sweep_experiment_name must be {tracking}"


@pytest.mark.parametrize("experiment", sorted(e for e in EXPERIMENTS if e.startswith("s1223")))
def test_every_s1223_experiment_drives_the_flapped_wing_with_its_own_table_model_and_limits(experiment, tmp_path):
    cfg = make(f"experiment={experiment}", "lap=Sakhir", f"paths.root={tmp_path}")
    assert cfg.aero.table_csv == f"{tmp_path}/data/processed/section/all.csv"
    assert cfg.aero.model_dir == f"{tmp_path}/models/s1223" and cfg.aero.hinge_x == 0.75
    assert cfg.vehicle.name == "f1" and (cfg.vehicle.reference_alpha_deg, cfg.vehicle.reference_flap_deg) == (5.0, 10.0)
    c = cfg.controller
    assert (c.alpha_deg, c.flap_deg, c.drs_alpha_deg, c.drs_flap_deg) == (5.0, 10.0, 5.0, -10.0)
    assert (c.alpha_min_deg, c.alpha_max_deg, c.flap_min_deg, c.flap_max_deg) == (2.0, 12.0, -10.0, 25.0)
    assert c.flap_rate_deg_s > c.alpha_rate_deg_s
    assert cfg.sim.method == "qss"  # the oracle's solver; the circuits' laps all use it


def test_no_experiment_file_is_left_untested():
    assert set(options("experiment")) == set(EXPERIMENTS)


@pytest.mark.parametrize(
    "search,app_keys",
    [
        ("rom_optuna", ROM_SEARCH_SPACE),
        ("controller_optuna", {"controller.w_drag", "controller.kappa_ref", "controller.preview_s"}),
    ],
)
def test_hparams_searches_compose_with_persistent_seeded_storage(search, app_keys, tmp_path):
    cfg = make(f"hparams_search={search}", f"paths.root={tmp_path}", "seed=11", hydra_cfg=True)
    sweeper = cfg.hydra.sweeper
    assert sweeper._target_.endswith("OptunaSweeper")
    assert sweeper.storage == f"sqlite:///{tmp_path}/optuna.db"
    assert sweeper.sampler._target_ == "aerorom.workflow.sweeps.ResumableTPESampler" and sweeper.sampler.seed == 11
    assert set(sweeper.params) == app_keys
    for key in app_keys:  # every searched key exists in the app's config
        group, name = key.split(".")
        assert name in cfg[group], f"{key} is searched but not in the {group} config"
    assert sweeper.study_name and "${" not in sweeper.study_name


def test_optuna_storage_env_override(tmp_path, monkeypatch):
    monkeypatch.setenv("OPTUNA_STORAGE", "postgresql://u:p@db/optuna")
    cfg = make("hparams_search=rom_optuna", hydra_cfg=True)
    assert cfg.hydra.sweeper.storage == "postgresql://u:p@db/optuna"


@pytest.mark.slow
@pytest.mark.parametrize("lap", options("lap"))
def test_a_lap_is_its_track_car_and_solver_set_by_hand(lap):
    """lap=<name> (the pipeline's drives) composes exactly what the explicit overrides give, on top of any
    experiment: the sprint with the default car and the ODE, a circuit with the F1 car and QSS."""
    by_hand = ["track=sprint", "vehicle=default", "sim.method=ode"]
    if lap != "sprint":
        name = [] if lap == "circuit" else [f"track.name={lap}"]
        by_hand = ["track=circuit", *name, "vehicle=f1", "sim.method=qss"]
    assert make("experiment=iteration4", f"lap={lap}") == make("experiment=iteration4", *by_hand)


def test_dvc_pipeline_depends_on_what_every_experiment_selects(tmp_path):
    """The lap stages' deps/params cover the model and controller each experiment really selects."""
    spec = yaml.safe_load((REPO / "dvc.yaml").read_text())
    experiments = next(v["experiments"] for v in spec["vars"] if "experiments" in v)
    variants = next(v["variants"] for v in spec["vars"] if "variants" in v)
    # every model config is trained and evaluated: a variant of the foreach stages, or in stages of its own
    commands = [body.get("cmd", "") for body in spec["stages"].values()]
    own = {m for m in options("model") if any(f"aerorom-train model={m} " in cmd for cmd in commands)}
    evaluated = {m for m in own if any(f"aerorom-evaluate model={m} " in cmd for cmd in commands)}
    assert own == evaluated
    assert set(variants) | own == set(options("model"))
    # the S1223 laps and the 2026 car's run in multirun stages of their own (one process over their experiments), on
    # the circuits: each composed with a lap, as the stage drives it, so its car is the one the lap really gets
    in_multirun: set[str] = set()
    for name in ("simulate_section", "simulate_2026"):
        stage = spec["stages"][name]
        swept = set(re.search(r"experiment=(\S+)", stage["cmd"]).group(1).split(","))
        assert not swept & in_multirun, name
        in_multirun |= swept
        stage_deps = set(stage["deps"])
        stage_params = {next(iter(p)) if isinstance(p, dict) else p for p in stage["params"]}
        for experiment in swept:
            cfg = make(f"experiment={experiment}", "lap=Sakhir", f"paths.root={tmp_path}")
            assert f"models/{cfg.model.name}" in stage_deps and "data/processed/section" in stage_deps
            assert {f"conf/experiment/{experiment}.yaml", f"conf/controller/{cfg.controller.kind}.yaml"} <= stage_params
            assert {f"conf/aero/{cfg.aero.kind}.yaml", f"conf/vehicle/{cfg.vehicle.name}.yaml"} <= stage_params
    assert set(experiments) | in_multirun == set(EXPERIMENTS) and not set(experiments) & in_multirun
    for stage in ("simulate",):
        body = spec["stages"][stage].get("do", spec["stages"][stage])
        for experiment, item in experiments.items():

            def expand(text: str, key: str = experiment, item: dict = item) -> str:  # DVC's ${key}, ${item.<field>}
                text = text.replace("${key}", key)
                return re.sub(r"\$\{item\.(\w+)\}", lambda m: str(item[m.group(1)]), text)

            deps = {expand(d) for d in body["deps"]}
            params = {expand(next(iter(p)) if isinstance(p, dict) else p) for p in body["params"]}
            cfg = make(f"experiment={experiment}", f"paths.root={tmp_path}")
            if cfg.aero.kind == "rom":
                assert f"models/{cfg.model.name}" in deps, (stage, experiment)
            assert f"conf/controller/{cfg.controller.kind}.yaml" in params, (stage, experiment)
            assert f"conf/aero/{cfg.aero.kind}.yaml" in params, (stage, experiment)


def test_the_known_top_level_keys_are_exactly_the_primary_configs():
    """check_root_keys refuses what conf/config.yaml does not define: its list must follow the file, or a section
    added there is refused by every app."""
    from aerorom.apps import compose
    from aerorom.config import ROOT_KEYS

    assert set(compose().keys()) == ROOT_KEYS - {"hydra"}

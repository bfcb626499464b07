# Primary config shared by every aerorom-* app (one tree, so `experiment=...` can set any group for any stage).
defaults:
  - paths: default
  - dataset: paper
  - model: iteration2
  - track: sprint
  - vehicle: default
  - controller: objective
  - aero: rom
  - sim: default
  - tracking: mlflow
  # the rear wing's section (conf/wing): naca (the groups above as they are) | s1223 (the flapped S1223: its table,
  # model, reference setting and flap limits)
  - wing: naca
  - _self_
  # one drive of the study's laps (conf/lap: the sprint, or a circuit with its car and solver); null: the groups above.
  # Before the experiment, so an experiment that names its own car (the 2026 car, vehicle=f1_2026) keeps it on a lap
  - lap: null
  - experiment: null
  - hparams_search: null

# Global seed: data splits, network initialisation, batching, wind disturbances.
seed: 42
# Name of the experiment (an `experiment=` config sets it); used for MLflow experiment names and output folders.
experiment_name: default
# Which iteration of the source study an experiment reproduces (an `experiment=` config sets it; an MLflow tag).
iteration: none

hydra:
  job:
    chdir: false
  help:
    # `aerorom-<app> --help` opens with what the app does and its main overrides (the app module's docstring)
    header: ${aerorom_app_help:${hydra.job.name}}
    footer: |-
      Any value above can be overridden (key=value); `-m` runs a multirun sweep. Config files: conf/ (see README).
      Use --hydra-help for Hydra's own options.
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S-%f}
  sweep:
    dir: multirun/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S-%f}
    # the job number, or the next free one if an earlier (resumed) sweep's folder has it: never one folder twice
    subdir: ${aerorom_job_folder:${hydra:sweep.dir},${hydra:job.num}}
  callbacks:
    # The run dir (or sweep dir) must not be the filesystem root, checked before Hydra creates it (aerorom.apps).
    output_guard:
      _target_: aerorom.apps.OutputGuard
    # A multirun is one MLflow parent run; every job's tracked_run becomes its child (see aerorom.workflow.tracking.multirun).
    mlflow_parent:
      _target_: aerorom.workflow.tracking.multirun.MultirunParentCallback

# aerorom-evaluate (schema aerorom.rom.evaluation.EvaluateConfig): speed-benchmark sizes (tests make them small) and
# the optional NeuralFoil comparison on the same test split.
evaluate:
  n_single: 2000
  # the ROM's batch, as NeuralFoil's (which is at most 10,000 queries a call): 40 chunks of forward.CHUNK_ROWS, so
  # the per-query figure is a steady state; 100,000 cost five repeats of ~2 s in evaluate@wing for the same figure
  n_batch: 10000
  repeats: 5
  xfoil_repeats: 3
  neuralfoil: true

# aerorom-simulate: extra copies of a lap's outputs at fixed paths (schema aerorom.simulation.experiment.PublishConfig).
# The DVC pipeline sets them; an ad-hoc run writes only into its own Hydra run folder.
publish:
  metrics_file: null
  trace_file: null
  plots_dir: null

# aerorom-compare (schema aerorom.simulation.compare.CompareConfig): every controller vs fixed and DRS, deciding with
# the ROM of `model` and with the XFOIL table.
compare:
  method: qss
  sprint_vehicle: default
  circuit_vehicle: f1
  circuits: [Spielberg, Catalunya, Hockenheim, Budapest, Montreal, Sakhir]
  out_dir: ${paths.reports_dir}/lap_compare
  metrics_file: ${paths.metrics_dir}/compare/qss.json
  workers: 0  # processes driving the laps (0: one per core; the table is the same whatever the number)
  deciders: [rom, xfoil_table]  # what the active controllers decide with (rom: the PI-ROM of `model`)
  driven: null  # an earlier table's CSV whose laps are taken as they are (dvc.yaml: compare reads compare_table's)

# aerorom-report (schema aerorom.workflow.report.ReportConfig): the stage-time CSVs of a pipeline run
# (aerorom-repro --out ...) drawn in the report; null: <paths.reports_dir>/pipeline_times.csv and
# pipeline_times_before.csv, each where it exists.
report:
  stage_times: null
  stage_times_before: null

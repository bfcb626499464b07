# The study as a DVC pipeline: data -> prepare -> train (per model variant) -> evaluate (per variant)
#   -> laps (per experiment: the sprint and the circuits) -> compare -> report.
# Every stage is one aerorom-* Hydra app run on the defaults in conf/ plus the overrides below; `params` point at the
# YAML files under conf/ that the stage reads, so a config change re-runs only the stages it touches.
# XFOIL's raw polars and the processed dataset are committed to git (cache: false), so `dvc repro` in a fresh clone
# starts at `train` and never re-runs XFOIL unless the dataset config or the XFOIL code changes.

vars:
  # model variant -> the model config it inherits from (Hydra defaults), so a change there re-trains it too, and the
  # dataset it is trained and tested on: `paper` reproduces the source study (test = unseen Re 1e6), `wing` is the
  # model the lap deploys (a seed ensemble; test = held-out cambers and Reynolds numbers inside the wing's operating
  # range). Each is trained (stage train) and evaluated (stage evaluate).
  - variants:
      physics: {base: iteration2, dataset: paper}
      iteration1: {base: iteration1, dataset: paper}
      iteration2: {base: iteration2, dataset: paper}
      tuned: {base: iteration2, dataset: paper}
      wing: {base: iteration2, dataset: wing}
  # conf/experiment/<name>.yaml: which ROM and controller each iteration of the study uses. Per experiment what its
  # laps read, so a change re-runs only the experiments it touches: its controller config (and the one that config
  # inherits from: predictive <- objective), its aero config, and what its controller decides with (the model
  # folder, or the XFOIL table itself for the passive baselines)
  - experiments:
      fixed: {controller: fixed, base: fixed, aero: xfoil_table, decider: data/processed/wing}
      drs: {controller: drs, base: drs, aero: xfoil_table, decider: data/processed/wing}
      iteration1: {controller: curvature, base: curvature, aero: rom, decider: models/iteration1}
      iteration2: {controller: curvature, base: curvature, aero: rom, decider: models/iteration2}
      iteration3: {controller: objective, base: objective, aero: rom, decider: models/iteration2}
      iteration4: {controller: predictive, base: objective, aero: rom, decider: models/wing}
  # the real circuits each experiment drives besides the sprint (conf/lap/<name>.yaml each; the outs of stage
  # `simulate` name each one)
  - circuits: Sakhir,Catalunya,Montreal,Budapest,Spielberg

stages:
  data:
    cmd: aerorom-data dataset=paper
    deps:
      - src/aerorom/data/xfoil.py
      - src/aerorom/data/naca.py
      - src/aerorom/data/spec.py
      - src/aerorom/data/generate.py
      - src/aerorom/data/polars.py
      - src/aerorom/apps/data.py
    params:
      - conf/dataset/paper.yaml:
    outs:
      # persist: polars already on disk are kept (the app re-runs XFOIL only for missing or changed ones)
      - data/raw/paper:
          cache: false
          persist: true
      # wall-clock figures live apart from the metrics, so `dvc metrics diff` shows only real changes
      - metrics/data/timing/paper.json:
          cache: false
    metrics:
      - metrics/data/paper.json:
          cache: false

  prepare:
    cmd: aerorom-prepare dataset=paper
    deps:
      - data/raw/paper
      - src/aerorom/data
      - src/aerorom/apps/prepare.py
    params:
      - conf/dataset/paper.yaml:
      - conf/config.yaml:
          - seed
    outs:
      - data/processed/paper:
          cache: false
    metrics:
      - metrics/prepare/paper.json:
          cache: false
    plots:
      # committed with the data it shows
      - reports/figures/prepare_paper_polars.png:
          cache: false

  # The wing dataset: the NACA m412 family the actuator moves through (camber 0-6 % in 0.5 % steps, Re 1.5e5-2e6,
  # alpha -8..20 deg); test/val hold out whole cambers and Reynolds numbers (interpolation, see conf/dataset/wing.yaml).
  data_wing:
    cmd: aerorom-data dataset=wing
    deps:
      - src/aerorom/data/xfoil.py
      - src/aerorom/data/naca.py
      - src/aerorom/data/spec.py
      - src/aerorom/data/generate.py
      - src/aerorom/data/polars.py
      - src/aerorom/apps/data.py
    params:
      - conf/dataset/wing.yaml:
    outs:
      - data/raw/wing:
          cache: false
          persist: true
      - metrics/data/timing/wing.json:
          cache: false
    metrics:
      - metrics/data/wing.json:
          cache: false

  prepare_wing:
    cmd: aerorom-prepare dataset=wing
    deps:
      - data/raw/wing
      - src/aerorom/data
      - src/aerorom/apps/prepare.py
    params:
      - conf/dataset/wing.yaml:
      - conf/config.yaml:
          - seed
    outs:
      - data/processed/wing:
          cache: false
    metrics:
      - metrics/prepare/wing.json:
          cache: false
    plots:
      - reports/figures/prepare_wing_polars.png:
          cache: false

  # The section dataset (issue 26): the Selig S1223 from its coordinate file, its 25 % chord plain flap at 12 angles
  # -10..25 deg (XFOIL's GDES FLAP), the wing's 12 Re, alpha -8..20 deg; test/val hold out whole flap angles and
  # Reynolds numbers (interpolation, see conf/dataset/section.yaml). Its polars are committed like the wing's.
  data_section:
    cmd: aerorom-data dataset=section
    deps:
      - src/aerorom/data/xfoil.py
      - src/aerorom/data/coordinates.py
      - src/aerorom/data/spec.py
      - src/aerorom/data/generate.py
      - src/aerorom/data/polars.py
      - src/aerorom/apps/data.py
    params:
      - conf/dataset/section.yaml:
    outs:
      - data/raw/section:
          cache: false
          persist: true
      - metrics/data/timing/section.json:
          cache: false
    metrics:
      - metrics/data/section.json:
          cache: false

  prepare_section:
    cmd: aerorom-prepare dataset=section
    deps:
      - data/raw/section
      - src/aerorom/data
      - src/aerorom/apps/prepare.py
    params:
      - conf/dataset/section.yaml:
      - conf/config.yaml:
          - seed
    outs:
      - data/processed/section:
          cache: false
    metrics:
      - metrics/prepare/section.json:
          cache: false
    plots:
      - reports/figures/prepare_section_polars.png:
          cache: false
      # the section at its flap angles, as XFOIL builds them
      - reports/figures/prepare_section_flaps.png:
          cache: false

  # The flapped section's PI-ROM (inputs alpha, flap deflection, Re; thin-airfoil flap theory as its baseline) and
  # its evaluation: per angle band, beside its physics baseline and NeuralFoil on the same flapped geometry.
  train_section:
    cmd: aerorom-train model=s1223 dataset=section
    deps:
      - data/processed/section
      - src/aerorom/data/tables.py
      - src/aerorom/rom
      - src/aerorom/apps/train.py
    params:
      - conf/model/s1223.yaml:
      - conf/model/iteration2.yaml:
      - conf/model/iteration1.yaml:
      - conf/dataset/section.yaml:
          - coordinate_section
      - conf/config.yaml:
          - seed
    outs:
      - models/s1223
    metrics:
      - metrics/train/s1223.json:
          cache: false
    plots:
      - reports/figures/rom/s1223/training_history.png
      - reports/figures/rom/s1223/history.csv:
          x: epoch
          y: val_loss

  evaluate_section:
    cmd: aerorom-evaluate model=s1223 dataset=section
    deps:
      - models/s1223
      - data/processed/section
      - src/aerorom/rom
      - src/aerorom/apps/evaluate.py
    params:
      - conf/model/s1223.yaml:
      - conf/model/iteration2.yaml:
      - conf/model/iteration1.yaml:
      - conf/dataset/section.yaml:
          - coordinate_section
      - conf/config.yaml:
          - evaluate
    metrics:
      - metrics/evaluate/s1223.json:
          cache: false
    outs:
      - metrics/evaluate/timing/s1223.json:
          cache: false
      - reports/figures/rom/s1223/per_re.csv
      - reports/figures/rom/s1223/targets.csv
      # PI-ROM, physics baseline and NeuralFoil (xlarge, xxxlarge) per angle band, per flap angle and per Re
      - reports/figures/rom/s1223/accuracy_bands.csv
      - reports/figures/rom/s1223/compare_per_flap_deg.csv
      - reports/figures/rom/s1223/compare_per_re.csv
    plots:
      - reports/figures/rom/s1223/predictions.csv:
          template: scatter
          x: cl
          y: cl_pred
          title: s1223 test split CL, XFOIL (x) vs ROM (y)
      - reports/figures/rom/s1223/parity.png
      - reports/figures/rom/s1223/polars.png
      - reports/figures/rom/s1223/error_heatmaps.png
      - reports/figures/rom/s1223/lift_surface.png
      - reports/figures/rom/s1223/prediction_time.png

  train:
    foreach: ${variants}
    do:
      cmd: aerorom-train model=${key} dataset=${item.dataset}
      deps:
        - data/processed/${item.dataset}
        - src/aerorom/data/tables.py
        - src/aerorom/rom
        - src/aerorom/apps/train.py
      params:
        - conf/model/${key}.yaml:
        # the configs it inherits: its base and the root of every chain (iteration2 <- iteration1)
        - conf/model/${item.base}.yaml:
        - conf/model/iteration1.yaml:
        - conf/config.yaml:
            - seed
      outs:
        - models/${key}
      metrics:
        - metrics/train/${key}.json:
            cache: false
      plots:
        - reports/figures/rom/${key}/training_history.png
        # the loss curves as data (drawn by the top-level `loss_*` plots below)
        - reports/figures/rom/${key}/history.csv:
            x: epoch
            y: val_loss

  evaluate:
    foreach: ${variants}
    do:
      cmd: aerorom-evaluate model=${key} dataset=${item.dataset}
      deps:
        - models/${key}
        - data/processed/${item.dataset}
        - src/aerorom/rom
        - src/aerorom/apps/evaluate.py
      params:
        - conf/model/${key}.yaml:
        - conf/model/${item.base}.yaml:
        - conf/config.yaml:
            - evaluate
      metrics:
        - metrics/evaluate/${key}.json:
            cache: false
      outs:
        - metrics/evaluate/timing/${key}.json:
            cache: false
        - reports/figures/rom/${key}/per_airfoil.csv
        - reports/figures/rom/${key}/per_re.csv
        - reports/figures/rom/${key}/targets.csv
        # the ROM beside NeuralFoil (xlarge, xxxlarge) on the same test points, per camber and per Re
        - reports/figures/rom/${key}/compare_per_camber.csv
        - reports/figures/rom/${key}/compare_per_re.csv
      plots:
        # parity (XFOIL against predicted) as data, next to the rendered figures
        - reports/figures/rom/${key}/predictions.csv:
            template: scatter
            x: cd
            y: cd_pred
            title: test split CD, XFOIL (x) vs ROM (y)
        - reports/figures/rom/${key}/parity.png
        - reports/figures/rom/${key}/polars.png
        - reports/figures/rom/${key}/error_heatmaps.png
        - reports/figures/rom/${key}/lift_surface.png
        - reports/figures/rom/${key}/prediction_time.png

  # The laps of one experiment (its vars entry: what they read, so a change re-runs only the experiments it
  # touches): the study's synthetic sprint (default car, ODE reference integrator) and the real circuits (racing lines
  # in shared/tracks beside the clone, F1-like car, QSS solver), one drive each of conf/lap. They run as one Hydra
  # multirun over lap=..., in one process (the basic launcher: imports, the MLflow store, the plant table and the
  # ROM once); each lap is its own MLflow run with its own files, named by its track (\${track.name} is left to Hydra).
  simulate:
    foreach: ${experiments}
    do:
      # compare_fixed=false: the fixed-wing baseline is its own experiment here, so it is not simulated twice
      cmd: >-
        aerorom-simulate --multirun experiment=${key} lap=sprint,${circuits} sim.compare_fixed=false
        'publish.metrics_file=metrics/simulate/${key}/\${track.name}.json'
        'publish.trace_file=reports/traces/${key}/\${track.name}.csv'
        'publish.plots_dir=reports/figures/simulate/${key}/\${track.name}'
      # deps, outs, metrics and plots: one entry per lap (DVC cannot expand a list into them)
      deps:
        - ${item.decider}
        - data/processed/wing
        - ../shared/tracks/racelines/Sakhir.csv
        - ../shared/tracks/racelines/Catalunya.csv
        - ../shared/tracks/racelines/Montreal.csv
        - ../shared/tracks/racelines/Budapest.csv
        - ../shared/tracks/racelines/Spielberg.csv
        - conf/lap
        - src/aerorom/simulation
        - src/aerorom/rom
        - src/aerorom/apps/simulate.py
      params:
        - conf/experiment/${key}.yaml:
        - conf/controller/${item.controller}.yaml:
        - conf/controller/${item.base}.yaml:
        - conf/aero/${item.aero}.yaml:
        - conf/track/sprint.yaml:
        - conf/track/circuit.yaml:
        - conf/vehicle/default.yaml:
        - conf/vehicle/f1.yaml:
        - conf/sim/default.yaml:
      outs:
        - metrics/simulate/${key}/timing/sprint.json:
            cache: false
        - metrics/simulate/${key}/timing/Sakhir.json:
            cache: false
        - metrics/simulate/${key}/timing/Catalunya.json:
            cache: false
        - metrics/simulate/${key}/timing/Montreal.json:
            cache: false
        - metrics/simulate/${key}/timing/Budapest.json:
            cache: false
        - metrics/simulate/${key}/timing/Spielberg.json:
            cache: false
        # what the experiment selected (iteration, model, controller): the report's study runs are tagged with it
        - metrics/simulate/${key}/experiment.yaml:
            cache: false
      metrics:
        - metrics/simulate/${key}/sprint.json:
            cache: false
        - metrics/simulate/${key}/Sakhir.json:
            cache: false
        - metrics/simulate/${key}/Catalunya.json:
            cache: false
        - metrics/simulate/${key}/Montreal.json:
            cache: false
        - metrics/simulate/${key}/Budapest.json:
            cache: false
        - metrics/simulate/${key}/Spielberg.json:
            cache: false
      plots:
        - reports/traces/${key}/sprint.csv: &trace
            x: s
            y: v
            title: speed (m/s) over distance (m)
        - reports/traces/${key}/Sakhir.csv: *trace
        - reports/traces/${key}/Catalunya.csv: *trace
        - reports/traces/${key}/Montreal.csv: *trace
        - reports/traces/${key}/Budapest.csv: *trace
        - reports/traces/${key}/Spielberg.csv: *trace
        - reports/figures/simulate/${key}/sprint
        - reports/figures/simulate/${key}/Sakhir
        - reports/figures/simulate/${key}/Catalunya
        - reports/figures/simulate/${key}/Montreal
        - reports/figures/simulate/${key}/Budapest
        - reports/figures/simulate/${key}/Spielberg

  # Every controller against fixed and DRS on the sprint and six circuits, each deciding with the PI-ROM and with the
  # XFOIL table: what having the ROM (instead of XFOIL) in the loop costs in lap time. compare_table drives the laps
  # that do not decide with the ROM (42 of 56, the passive controllers' and those deciding with the table), so a new
  # wing model re-drives only the ROM's 14 in compare, which takes the others from compare_table's CSV as they are.
  compare_table:
    cmd: >-
      aerorom-compare compare.deciders=[xfoil_table] compare.out_dir=reports/lap_compare_table
      compare.metrics_file=null
    deps:
      - data/processed/wing
      - src/aerorom/simulation
      - src/aerorom/rom
      - src/aerorom/apps/compare.py
    params:
      - conf/vehicle/default.yaml:
      - conf/vehicle/f1.yaml:
      - conf/sim/default.yaml:
      - conf/config.yaml:
          - compare
    outs:
      - reports/lap_compare_table:
          cache: false

  compare:
    cmd: aerorom-compare model=wing compare.driven=reports/lap_compare_table/compare_qss.csv
    deps:
      - models/wing
      - reports/lap_compare_table/compare_qss.csv
      - data/processed/wing
      - src/aerorom/simulation
      - src/aerorom/rom
      - src/aerorom/apps/compare.py
    params:
      - conf/vehicle/default.yaml:
      - conf/vehicle/f1.yaml:
      - conf/sim/default.yaml:
      - conf/config.yaml:
          - compare
    outs:
      - reports/lap_compare:
          cache: false
      - metrics/compare/timing/qss.json:
          cache: false
    metrics:
      - metrics/compare/qss.json:
          cache: false

  # The flapped S1223 rear wing (conf/wing/s1223.yaml: alpha and flap actuators, the section's XFOIL table as the
  # plant) on the five circuits with fixed, drs, predictive (deciding with models/s1223) and the oracle: one multirun
  # process, one MLflow run per lap. Each experiment's metrics, traces and figures are one folder (twenty laps: DVC
  # cannot expand a list into outs; the metrics in git, traces and figures in DVC's cache as the other laps');
  # compare_section tables them and its metrics file is what `dvc metrics` shows.
  simulate_section:
    cmd: >-
      aerorom-simulate --multirun experiment=s1223_fixed,s1223_drs,s1223_predictive,s1223_oracle
      lap=${circuits} sim.compare_fixed=false
      'publish.metrics_file=metrics/simulate/\${experiment_name}/\${track.name}.json'
      'publish.trace_file=reports/traces/\${experiment_name}/\${track.name}.csv'
      'publish.plots_dir=reports/figures/simulate/\${experiment_name}/\${track.name}'
    deps:
      - models/s1223
      - data/processed/section
      - ../shared/tracks/racelines/Sakhir.csv
      - ../shared/tracks/racelines/Catalunya.csv
      - ../shared/tracks/racelines/Montreal.csv
      - ../shared/tracks/racelines/Budapest.csv
      - ../shared/tracks/racelines/Spielberg.csv
      - conf/lap
      - src/aerorom/simulation
      - src/aerorom/rom
      - src/aerorom/apps/simulate.py
    params:
      - conf/wing/s1223.yaml:
      - conf/experiment/s1223_fixed.yaml:
      - conf/experiment/s1223_drs.yaml:
      - conf/experiment/s1223_predictive.yaml:
      - conf/experiment/s1223_oracle.yaml:
      - conf/controller/fixed.yaml:
      - conf/controller/drs.yaml:
      - conf/controller/objective.yaml:
      - conf/controller/predictive.yaml:
      - conf/controller/oracle.yaml:
      - conf/aero/rom.yaml:
      - conf/aero/xfoil_table.yaml:
      - conf/vehicle/f1.yaml:
      - conf/track/circuit.yaml:
      - conf/sim/default.yaml:
    outs:
      - metrics/simulate/s1223_fixed:
          cache: false
      - reports/traces/s1223_fixed
      - reports/figures/simulate/s1223_fixed
      - metrics/simulate/s1223_drs:
          cache: false
      - reports/traces/s1223_drs
      - reports/figures/simulate/s1223_drs
      - metrics/simulate/s1223_predictive:
          cache: false
      - reports/traces/s1223_predictive
      - reports/figures/simulate/s1223_predictive
      - metrics/simulate/s1223_oracle:
          cache: false
      - reports/traces/s1223_oracle
      - reports/figures/simulate/s1223_oracle

  compare_section:
    cmd: >-
      aerorom-compare '+compare.laps={fixed:s1223_fixed,drs:s1223_drs,predictive:s1223_predictive,oracle:s1223_oracle}'
      'compare.circuits=[${circuits}]' compare.out_dir=reports/lap_compare_s1223
      compare.metrics_file=metrics/compare/s1223.json
    deps:
      - metrics/simulate/s1223_fixed
      - metrics/simulate/s1223_drs
      - metrics/simulate/s1223_predictive
      - metrics/simulate/s1223_oracle
      - src/aerorom/simulation/compare.py
      - src/aerorom/apps/compare.py
    outs:
      - reports/lap_compare_s1223:
          cache: false
    metrics:
      - metrics/compare/s1223.json:
          cache: false

  # Issue 27: the 2026-style car (vehicle=f1_2026: a flapped front and a flapped rear wing, both the S1223 section,
  # wing=s1223) on the five circuits with fixed, drs (rear flap only), two_mode (Corner / Straight Mode: both flaps to
  # their low-drag stop in zones found from the racing line), partial (two_mode opening the front flap only),
  # predictive (both flaps within a balance band) and the oracle: one multirun process, as simulate_section. A swept
  # experiment never reaches the multirun's parent run, so the parent (and with it every lap run: children sit with
  # their parent) is put into the MLflow experiment active_aero_2026 here, not by the experiment configs.
  simulate_2026:
    cmd: >-
      aerorom-simulate --multirun
      experiment=aa2026_fixed,aa2026_drs,aa2026_two_mode,aa2026_partial,aa2026_predictive,aa2026_oracle
      lap=${circuits} sim.compare_fixed=false tracking.sweep_experiment_name=active_aero_2026
      'publish.metrics_file=metrics/simulate/\${experiment_name}/\${track.name}.json'
      'publish.trace_file=reports/traces/\${experiment_name}/\${track.name}.csv'
      'publish.plots_dir=reports/figures/simulate/\${experiment_name}/\${track.name}'
    deps:
      - models/s1223
      - data/processed/section
      - ../shared/tracks/racelines/Sakhir.csv
      - ../shared/tracks/racelines/Catalunya.csv
      - ../shared/tracks/racelines/Montreal.csv
      - ../shared/tracks/racelines/Budapest.csv
      - ../shared/tracks/racelines/Spielberg.csv
      - conf/lap
      - src/aerorom/simulation
      - src/aerorom/rom
      - src/aerorom/apps/simulate.py
    params:
      - conf/wing/s1223.yaml:
      - conf/vehicle/f1_2026.yaml:
      - conf/experiment/aa2026_fixed.yaml:
      - conf/experiment/aa2026_drs.yaml:
      - conf/experiment/aa2026_two_mode.yaml:
      - conf/experiment/aa2026_partial.yaml:
      - conf/experiment/aa2026_predictive.yaml:
      - conf/experiment/aa2026_oracle.yaml:
      - conf/controller/fixed.yaml:
      - conf/controller/drs.yaml:
      - conf/controller/two_mode.yaml:
      - conf/controller/objective.yaml:
      - conf/controller/predictive.yaml:
      - conf/controller/oracle.yaml:
      - conf/aero/rom.yaml:
      - conf/aero/xfoil_table.yaml:
      - conf/vehicle/f1.yaml:
      - conf/track/circuit.yaml:
      - conf/sim/default.yaml:
    outs:
      - metrics/simulate/aa2026_fixed:
          cache: false
      - reports/traces/aa2026_fixed
      - reports/figures/simulate/aa2026_fixed
      - metrics/simulate/aa2026_drs:
          cache: false
      - reports/traces/aa2026_drs
      - reports/figures/simulate/aa2026_drs
      - metrics/simulate/aa2026_two_mode:
          cache: false
      - reports/traces/aa2026_two_mode
      - reports/figures/simulate/aa2026_two_mode
      - metrics/simulate/aa2026_partial:
          cache: false
      - reports/traces/aa2026_partial
      - reports/figures/simulate/aa2026_partial
      - metrics/simulate/aa2026_predictive:
          cache: false
      - reports/traces/aa2026_predictive
      - reports/figures/simulate/aa2026_predictive
      - metrics/simulate/aa2026_oracle:
          cache: false
      - reports/traces/aa2026_oracle
      - reports/figures/simulate/aa2026_oracle

  # The 2026 laps' table: lap time, drag energy, the largest aero-balance shift and each controller's share of the
  # oracle's gain over fixed, per circuit; its run goes to the laps' MLflow experiment
  compare_2026:
    cmd: >-
      aerorom-compare
      '+compare.laps={fixed:aa2026_fixed,drs:aa2026_drs,two_mode:aa2026_two_mode,partial:aa2026_partial,predictive:aa2026_predictive,oracle:aa2026_oracle}'
      'compare.circuits=[${circuits}]' compare.out_dir=reports/lap_compare_2026
      compare.metrics_file=metrics/compare/2026.json tracking.experiment_name=active_aero_2026
    deps:
      - metrics/simulate/aa2026_fixed
      - metrics/simulate/aa2026_drs
      - metrics/simulate/aa2026_two_mode
      - metrics/simulate/aa2026_partial
      - metrics/simulate/aa2026_predictive
      - metrics/simulate/aa2026_oracle
      - src/aerorom/simulation/compare.py
      - src/aerorom/apps/compare.py
    outs:
      - reports/lap_compare_2026:
          cache: false
    metrics:
      - metrics/compare/2026.json:
          cache: false

  # The car against TUM's open-source laptime-simulation (lap times, cornering speeds on circles, DRS gain).
  reference:
    cmd: aerorom-reference
    deps:
      - ../shared/tracks/reference_laptimes.csv
      - ../shared/tracks/racelines
      - data/processed/wing
      - src/aerorom/simulation
      - src/aerorom/apps/reference.py
    params:
      - conf/vehicle/f1.yaml:
      - conf/track/circuit.yaml:
      - conf/aero/rom.yaml:
          - table_csv
    outs:
      - reports/lap_reference:
          cache: false

  # The wing model's test error beside interpolating the neighbouring polars (what the data themselves allow):
  # per angle-of-attack band, and the estimate of XFOIL's own polar-to-polar scatter. (ROM inference speed is not a
  # result of the study: `python benchmarks/rom_speed.py` by hand, see docs/performance.md.)
  floor:
    cmd: aerorom-floor model=wing dataset=wing
    deps:
      - data/processed/wing
      - models/wing
      - src/aerorom/data/tables.py
      - src/aerorom/rom
      - src/aerorom/apps/floor.py
    metrics:
      - metrics/floor/wing.json:
          cache: false

  # Reads reports/pipeline_times.csv (and pipeline_times_before.csv) if present, but not as a dependency: the
  # runner (aerorom-repro) writes it after the run it times.
  report:
    cmd: aerorom-report
    deps:
      # the section dataset's points and split, for the report's part on the flapped section
      - metrics/prepare/section.json
      - reports/lap_compare_s1223
      # the 2026 car's laps table and headline figures, for the report's part on active aero
      - reports/lap_compare_2026
      - metrics/compare/2026.json
      - metrics/evaluate
      - metrics/floor
      - metrics/simulate
      - reports/lap_compare
      - reports/lap_reference
      - src/aerorom/workflow/report
      - src/aerorom/apps/report.py
    params:
      - conf/config.yaml:
          - report
    outs:
      - reports/report.md:
          cache: false
      - reports/tables:
          cache: false
    plots:
      - reports/figures/report_accuracy.png:
          cache: false
      - reports/figures/report_lap_time.png:
          cache: false
      - reports/figures/report_energy_drag.png:
          cache: false

# Data-driven charts (`dvc plots show`): the training curves of every variant, and one chart per track with the
# speed trace of every wing strategy over distance.
plots:
  - loss_physics:
      title: "physics - training and validation loss"
      x: epoch
      y_label: weighted MSE of standardised residuals
      y:
        reports/figures/rom/physics/history.csv: [train_loss, val_loss]
  - loss_iteration1:
      title: "iteration1 - training and validation loss"
      x: epoch
      y_label: weighted MSE of standardised residuals
      y:
        reports/figures/rom/iteration1/history.csv: [train_loss, val_loss]
  - loss_iteration2:
      title: "iteration2 - training and validation loss"
      x: epoch
      y_label: weighted MSE of standardised residuals
      y:
        reports/figures/rom/iteration2/history.csv: [train_loss, val_loss]
  - loss_tuned:
      title: "tuned - training and validation loss"
      x: epoch
      y_label: weighted MSE of standardised residuals
      y:
        reports/figures/rom/tuned/history.csv: [train_loss, val_loss]
  - loss_wing:
      title: "wing (the held-out fit of the first member) - training and validation loss"
      x: epoch
      y_label: weighted huber loss of standardised residuals
      y:
        reports/figures/rom/wing/history.csv: [train_loss, val_loss]
  - sprint_speed:
      title: "sprint - speed (m/s) over distance (m)"
      x: s
      y:
        reports/traces/fixed/sprint.csv: v
        reports/traces/drs/sprint.csv: v
        reports/traces/iteration1/sprint.csv: v
        reports/traces/iteration2/sprint.csv: v
        reports/traces/iteration3/sprint.csv: v
        reports/traces/iteration4/sprint.csv: v
  - Sakhir_speed:
      title: "Sakhir - speed (m/s) over distance (m)"
      x: s
      y:
        reports/traces/fixed/Sakhir.csv: v
        reports/traces/drs/Sakhir.csv: v
        reports/traces/iteration1/Sakhir.csv: v
        reports/traces/iteration2/Sakhir.csv: v
        reports/traces/iteration3/Sakhir.csv: v
        reports/traces/iteration4/Sakhir.csv: v
  - Catalunya_speed:
      title: "Catalunya - speed (m/s) over distance (m)"
      x: s
      y:
        reports/traces/fixed/Catalunya.csv: v
        reports/traces/drs/Catalunya.csv: v
        reports/traces/iteration1/Catalunya.csv: v
        reports/traces/iteration2/Catalunya.csv: v
        reports/traces/iteration3/Catalunya.csv: v
        reports/traces/iteration4/Catalunya.csv: v
  - Montreal_speed:
      title: "Montreal - speed (m/s) over distance (m)"
      x: s
      y:
        reports/traces/fixed/Montreal.csv: v
        reports/traces/drs/Montreal.csv: v
        reports/traces/iteration1/Montreal.csv: v
        reports/traces/iteration2/Montreal.csv: v
        reports/traces/iteration3/Montreal.csv: v
        reports/traces/iteration4/Montreal.csv: v
  - Budapest_speed:
      title: "Budapest - speed (m/s) over distance (m)"
      x: s
      y:
        reports/traces/fixed/Budapest.csv: v
        reports/traces/drs/Budapest.csv: v
        reports/traces/iteration1/Budapest.csv: v
        reports/traces/iteration2/Budapest.csv: v
        reports/traces/iteration3/Budapest.csv: v
        reports/traces/iteration4/Budapest.csv: v
  - Spielberg_speed:
      title: "Spielberg - speed (m/s) over distance (m)"
      x: s
      y:
        reports/traces/fixed/Spielberg.csv: v
        reports/traces/drs/Spielberg.csv: v
        reports/traces/iteration1/Spielberg.csv: v
        reports/traces/iteration2/Spielberg.csv: v
        reports/traces/iteration3/Spielberg.csv: v
        reports/traces/iteration4/Spielberg.csv: v

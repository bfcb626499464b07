# The study as a DVC pipeline: data -> prepare -> train (per model variant) -> evaluate (per variant)
#   -> simulate (per experiment x track) -> report.
# Every stage is an aerorom-* Hydra app run on the defaults in conf/ plus the overrides below; `params` point at the
# YAML files under conf/ that the stage reads, so a config change re-runs only the stages it touches.
# XFOIL's raw polars and the processed dataset are committed to git (cache: false), so `dvc repro` in a fresh clone
# starts at `train` and never re-runs XFOIL unless the dataset config or the XFOIL code changes.

vars:
  # model variant -> the model config it inherits from (Hydra defaults), so a change there re-trains it too
  - variants:
      physics: {base: iteration2}
      iteration1: {base: iteration1}
      iteration2: {base: iteration2}
      tuned: {base: iteration2}
  # One lap per experiment x track. Each entry names the model and controller its conf/experiment/<experiment>.yaml
  # selects (for deps/params) and the track: the study's synthetic sprint with the default car and the reference
  # ODE integrator, and five real circuits (racing lines from shared/tracks beside the clone) with the F1-like car
  # and the much faster quasi-steady-state solver, which keeps the pipeline inside its 30-minute budget on 2 cores.
  - laps:
      fixed-sprint: {experiment: fixed, model: iteration2, controller: fixed, controller_base: fixed, track: sprint, args: "track=sprint vehicle=default sim.method=ode", track_conf: sprint, vehicle: default, track_file: conf/track/sprint.yaml}
      fixed-Sakhir: {experiment: fixed, model: iteration2, controller: fixed, controller_base: fixed, track: Sakhir, args: "track=circuit track.name=Sakhir vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Sakhir.csv}
      fixed-Catalunya: {experiment: fixed, model: iteration2, controller: fixed, controller_base: fixed, track: Catalunya, args: "track=circuit track.name=Catalunya vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Catalunya.csv}
      fixed-Montreal: {experiment: fixed, model: iteration2, controller: fixed, controller_base: fixed, track: Montreal, args: "track=circuit track.name=Montreal vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Montreal.csv}
      fixed-Budapest: {experiment: fixed, model: iteration2, controller: fixed, controller_base: fixed, track: Budapest, args: "track=circuit track.name=Budapest vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Budapest.csv}
      fixed-Spielberg: {experiment: fixed, model: iteration2, controller: fixed, controller_base: fixed, track: Spielberg, args: "track=circuit track.name=Spielberg vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Spielberg.csv}
      drs-sprint: {experiment: drs, model: iteration2, controller: drs, controller_base: drs, track: sprint, args: "track=sprint vehicle=default sim.method=ode", track_conf: sprint, vehicle: default, track_file: conf/track/sprint.yaml}
      drs-Sakhir: {experiment: drs, model: iteration2, controller: drs, controller_base: drs, track: Sakhir, args: "track=circuit track.name=Sakhir vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Sakhir.csv}
      drs-Catalunya: {experiment: drs, model: iteration2, controller: drs, controller_base: drs, track: Catalunya, args: "track=circuit track.name=Catalunya vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Catalunya.csv}
      drs-Montreal: {experiment: drs, model: iteration2, controller: drs, controller_base: drs, track: Montreal, args: "track=circuit track.name=Montreal vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Montreal.csv}
      drs-Budapest: {experiment: drs, model: iteration2, controller: drs, controller_base: drs, track: Budapest, args: "track=circuit track.name=Budapest vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Budapest.csv}
      drs-Spielberg: {experiment: drs, model: iteration2, controller: drs, controller_base: drs, track: Spielberg, args: "track=circuit track.name=Spielberg vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Spielberg.csv}
      iteration1-sprint: {experiment: iteration1, model: iteration1, controller: curvature, controller_base: curvature, track: sprint, args: "track=sprint vehicle=default sim.method=ode", track_conf: sprint, vehicle: default, track_file: conf/track/sprint.yaml}
      iteration1-Sakhir: {experiment: iteration1, model: iteration1, controller: curvature, controller_base: curvature, track: Sakhir, args: "track=circuit track.name=Sakhir vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Sakhir.csv}
      iteration1-Catalunya: {experiment: iteration1, model: iteration1, controller: curvature, controller_base: curvature, track: Catalunya, args: "track=circuit track.name=Catalunya vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Catalunya.csv}
      iteration1-Montreal: {experiment: iteration1, model: iteration1, controller: curvature, controller_base: curvature, track: Montreal, args: "track=circuit track.name=Montreal vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Montreal.csv}
      iteration1-Budapest: {experiment: iteration1, model: iteration1, controller: curvature, controller_base: curvature, track: Budapest, args: "track=circuit track.name=Budapest vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Budapest.csv}
      iteration1-Spielberg: {experiment: iteration1, model: iteration1, controller: curvature, controller_base: curvature, track: Spielberg, args: "track=circuit track.name=Spielberg vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Spielberg.csv}
      iteration2-sprint: {experiment: iteration2, model: iteration2, controller: curvature, controller_base: curvature, track: sprint, args: "track=sprint vehicle=default sim.method=ode", track_conf: sprint, vehicle: default, track_file: conf/track/sprint.yaml}
      iteration2-Sakhir: {experiment: iteration2, model: iteration2, controller: curvature, controller_base: curvature, track: Sakhir, args: "track=circuit track.name=Sakhir vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Sakhir.csv}
      iteration2-Catalunya: {experiment: iteration2, model: iteration2, controller: curvature, controller_base: curvature, track: Catalunya, args: "track=circuit track.name=Catalunya vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Catalunya.csv}
      iteration2-Montreal: {experiment: iteration2, model: iteration2, controller: curvature, controller_base: curvature, track: Montreal, args: "track=circuit track.name=Montreal vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Montreal.csv}
      iteration2-Budapest: {experiment: iteration2, model: iteration2, controller: curvature, controller_base: curvature, track: Budapest, args: "track=circuit track.name=Budapest vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Budapest.csv}
      iteration2-Spielberg: {experiment: iteration2, model: iteration2, controller: curvature, controller_base: curvature, track: Spielberg, args: "track=circuit track.name=Spielberg vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Spielberg.csv}
      iteration3-sprint: {experiment: iteration3, model: iteration2, controller: objective, controller_base: objective, track: sprint, args: "track=sprint vehicle=default sim.method=ode", track_conf: sprint, vehicle: default, track_file: conf/track/sprint.yaml}
      iteration3-Sakhir: {experiment: iteration3, model: iteration2, controller: objective, controller_base: objective, track: Sakhir, args: "track=circuit track.name=Sakhir vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Sakhir.csv}
      iteration3-Catalunya: {experiment: iteration3, model: iteration2, controller: objective, controller_base: objective, track: Catalunya, args: "track=circuit track.name=Catalunya vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Catalunya.csv}
      iteration3-Montreal: {experiment: iteration3, model: iteration2, controller: objective, controller_base: objective, track: Montreal, args: "track=circuit track.name=Montreal vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Montreal.csv}
      iteration3-Budapest: {experiment: iteration3, model: iteration2, controller: objective, controller_base: objective, track: Budapest, args: "track=circuit track.name=Budapest vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Budapest.csv}
      iteration3-Spielberg: {experiment: iteration3, model: iteration2, controller: objective, controller_base: objective, track: Spielberg, args: "track=circuit track.name=Spielberg vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Spielberg.csv}
      iteration4-sprint: {experiment: iteration4, model: tuned, controller: predictive, controller_base: objective, track: sprint, args: "track=sprint vehicle=default sim.method=ode", track_conf: sprint, vehicle: default, track_file: conf/track/sprint.yaml}
      iteration4-Sakhir: {experiment: iteration4, model: tuned, controller: predictive, controller_base: objective, track: Sakhir, args: "track=circuit track.name=Sakhir vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Sakhir.csv}
      iteration4-Catalunya: {experiment: iteration4, model: tuned, controller: predictive, controller_base: objective, track: Catalunya, args: "track=circuit track.name=Catalunya vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Catalunya.csv}
      iteration4-Montreal: {experiment: iteration4, model: tuned, controller: predictive, controller_base: objective, track: Montreal, args: "track=circuit track.name=Montreal vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Montreal.csv}
      iteration4-Budapest: {experiment: iteration4, model: tuned, controller: predictive, controller_base: objective, track: Budapest, args: "track=circuit track.name=Budapest vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Budapest.csv}
      iteration4-Spielberg: {experiment: iteration4, model: tuned, controller: predictive, controller_base: objective, track: Spielberg, args: "track=circuit track.name=Spielberg vehicle=f1 sim.method=qss", track_conf: circuit, vehicle: f1, track_file: ../shared/tracks/racelines/Spielberg.csv}

stages:
  data:
    cmd: aerorom-data dataset=paper
    deps:
      - src/aerorom/xfoil.py
      - src/aerorom/polars.py
      - src/aerorom/dataset.py
      - src/aerorom/apps/data.py
    params:
      - conf/dataset/paper.yaml:
    outs:
      # persist: polars already on disk are kept (the app re-runs XFOIL only for missing or changed ones)
      - data/raw/paper:
          cache: false
          persist: true
    metrics:
      - metrics/data/paper.json:
          cache: false

  prepare:
    cmd: aerorom-prepare dataset=paper
    deps:
      - data/raw/paper
      - src/aerorom/polars.py
      - src/aerorom/dataset.py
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

  train:
    foreach: ${variants}
    do:
      cmd: aerorom-train model=${key}
      deps:
        - data/processed/paper
        - src/aerorom/physics/airfoil.py
        - src/aerorom/rom
        - src/aerorom/apps/train.py
      params:
        - conf/model/${key}.yaml:
        - conf/model/${item.base}.yaml:
        - conf/config.yaml:
            - seed
      outs:
        - models/${key}
      metrics:
        - metrics/train/${key}.json:
            cache: false
      plots:
        - reports/figures/rom/${key}/training_history.png

  evaluate:
    foreach: ${variants}
    do:
      cmd: aerorom-evaluate model=${key}
      deps:
        - models/${key}
        - data/processed/paper
        - src/aerorom/evaluation.py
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
        - reports/figures/rom/${key}/predictions.csv
        - reports/figures/rom/${key}/per_airfoil.csv
        - reports/figures/rom/${key}/per_re.csv
        - reports/figures/rom/${key}/targets.csv
      plots:
        - reports/figures/rom/${key}/parity.png
        - reports/figures/rom/${key}/polars.png
        - reports/figures/rom/${key}/error_heatmaps.png
        - reports/figures/rom/${key}/lift_surface.png
        - reports/figures/rom/${key}/prediction_time.png

  simulate:
    foreach: ${laps}
    do:
      # compare_fixed=false: the fixed-wing baseline is its own experiment here, so it is not simulated twice
      cmd: >-
        aerorom-simulate experiment=${item.experiment} ${item.args} sim.compare_fixed=false
        sim.metrics_file=metrics/simulate/${item.experiment}/${item.track}.json
        sim.trace_file=reports/traces/${item.experiment}/${item.track}.csv
        sim.plots_dir=reports/figures/simulate/${item.experiment}/${item.track}
      deps:
        - models/${item.model}
        - data/processed/paper
        - ${item.track_file}
        - src/aerorom/track.py
        - src/aerorom/vehicle.py
        - src/aerorom/aero.py
        - src/aerorom/control.py
        - src/aerorom/physics/wing.py
        - src/aerorom/simulation
        - src/aerorom/apps/simulate.py
      params:
        - conf/experiment/${item.experiment}.yaml:
        - conf/controller/${item.controller}.yaml:
        - conf/controller/${item.controller_base}.yaml:
        - conf/track/${item.track_conf}.yaml:
        - conf/vehicle/${item.vehicle}.yaml:
        - conf/sim/default.yaml:
        - conf/aero/rom.yaml:
      metrics:
        - metrics/simulate/${item.experiment}/${item.track}.json:
            cache: false
      plots:
        - reports/traces/${item.experiment}/${item.track}.csv:
            x: s
            y: v
            title: speed (m/s) over distance (m)
        - reports/figures/simulate/${item.experiment}/${item.track}

  # Every controller against fixed and DRS on the sprint and six circuits, each deciding with the PI-ROM and with the
  # XFOIL table: what having the ROM (instead of XFOIL) in the loop costs in lap time.
  compare:
    cmd: >-
      python benchmarks/lap_compare.py --method qss --model models/iteration2 --out reports/lap_compare
      --metrics metrics/compare/qss.json
    deps:
      - benchmarks/lap_compare.py
      - models/iteration2
      - data/processed/paper
      - src/aerorom/track.py
      - src/aerorom/vehicle.py
      - src/aerorom/aero.py
      - src/aerorom/control.py
      - src/aerorom/physics/wing.py
      - src/aerorom/simulation
    params:
      - conf/vehicle/default.yaml:
      - conf/vehicle/f1.yaml:
    outs:
      - reports/lap_compare:
          cache: false
    metrics:
      - metrics/compare/qss.json:
          cache: false

  report:
    cmd: aerorom-report
    deps:
      - metrics/evaluate
      - metrics/simulate
      - reports/lap_compare
      - src/aerorom/report.py
      - src/aerorom/apps/report.py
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

# One chart per track: the speed trace of every wing strategy over distance (`dvc plots show`).
plots:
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

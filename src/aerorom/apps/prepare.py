"""aerorom-prepare: raw XFOIL polars -> cleaned, outlier-flagged, split tables.

Reads <paths.raw_dir>/<dataset.name>/*.pol and writes <paths.processed_dir>/<dataset.name>/{all,train,val,test}.csv,
cleaning_report.csv (per polar: dropped points and why, outliers), the polar plot
<paths.reports_dir>/figures/prepare_<dataset.name>_polars.png and <paths.metrics_dir>/prepare/<dataset.name>.json.
A flapped dataset (dataset.coordinate_section) also gets the section at its flap angles, as XFOIL builds them,
<paths.reports_dir>/figures/prepare_<dataset.name>_flaps.png, and its polar plot shows six of its flap angles.

Main overrides: dataset=paper|wing|section|...  seed=42 (seeded validation hold-out)
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import hydra_app
from aerorom.config import validate


def run(cfg: DictConfig) -> dict:
    from aerorom.data.plots import plot_polars
    from aerorom.data.prepare import prepare, require_raw
    from aerorom.data.spec import DatasetConfig
    from aerorom.io import save_figure, write_json
    from aerorom.workflow.tracking.runs import tracked_run

    spec = validate(cfg, {"dataset": DatasetConfig})["dataset"]
    raw_dir = Path(cfg.paths.raw_dir) / spec.name
    processed_dir = Path(cfg.paths.processed_dir) / spec.name
    require_raw(spec, raw_dir)  # before the MLflow store is touched
    with tracked_run(cfg, stage="prepare") as tracker:
        result = prepare(spec, raw_dir, processed_dir, seed=int(cfg.seed))
        metrics = result.summary
        write_json(Path(cfg.paths.metrics_dir) / "prepare" / f"{spec.name}.json", metrics)
        figures_dir = Path(cfg.paths.reports_dir) / "figures"
        figures = [save_figure(figures_dir / f"prepare_{spec.name}_polars.png", plot_polars(_shown(result, spec)))]
        if spec.coordinate_section is not None:
            figures.append(save_figure(figures_dir / f"prepare_{spec.name}_flaps.png", _flap_figure(spec)))
        tracker.log_metrics(metrics)
        tracker.log_artifact(processed_dir / "cleaning_report.csv", "data")
        for figure in figures:
            tracker.log_artifact(figure, "figures")
    print(result.report.drop(columns=["file"]).to_string(index=False))
    print(", ".join(f"{k}={v}" for k, v in metrics.items()))
    return metrics


def _shown(result, spec):
    """The table the polar figure draws: as it is, or for a flapped section six of its flap angles, evenly spread
    (the held-out ones among them show in their split's line style), each one panel."""
    table = result.tables["all"]
    if spec.coordinate_section is None:
        return table
    import numpy as np

    flaps = sorted(spec.coordinate_section.flap_deg)
    picked = [flaps[i] for i in np.unique(np.round(np.linspace(0, len(flaps) - 1, min(6, len(flaps)))).astype(int))]
    shown = table[table["flap_deg"].isin(picked)].sort_values(["flap_deg", "re", "alpha_deg"], kind="stable")
    return shown.assign(airfoil=[f"{a} flap {d:g} deg" for a, d in zip(shown["airfoil"], shown["flap_deg"])])


def _flap_figure(spec):
    """The section at every flap angle of the dataset, XFOIL's own flapped contours (one short XFOIL run each)."""
    from aerorom.data.plots import plot_flapped_section
    from aerorom.data.xfoil import flap_geometry

    section = spec.coordinate_section
    return plot_flapped_section([flap_geometry(section.airfoil, d, section.hinge_x) for d in section.flap_deg])


main = hydra_app(run)

if __name__ == "__main__":
    main()

"""Prepare: raw XFOIL polars -> one cleaned, outlier-flagged, split table (``{all,train,val,test}.csv``)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from aerorom.data import coordinates, xfoil
from aerorom.data.cleaning import DROP_REASONS, clean_polar, flag_outliers
from aerorom.data.generate import MANIFEST_NAME, check_raw, file_digest, read_manifest
from aerorom.data.naca import naca4_params
from aerorom.data.polars import POLAR_COLUMNS, parse_polar
from aerorom.data.spec import CoordinateSectionConfig, DatasetConfig, jobs
from aerorom.data.splits import assign_splits
from aerorom.data.tables import COLUMNS, FLAP_COLUMN, FLAPPED_COLUMNS, POLAR_VALUES
from aerorom.io import write_csv


@dataclass
class PrepareResult:
    tables: dict[str, pd.DataFrame]  # all, train, val, test
    report: pd.DataFrame  # one row per polar: requested, converged, dropped per reason, outliers, kept, split

    @property
    def summary(self) -> dict[str, int]:
        out = {f"points_{name}": len(t) for name, t in self.tables.items()}
        # a flapped dataset's report also counts its separated band (BAND_COLUMNS); the others have no such columns
        for col in ["not_converged", *DROP_REASONS, "outlier", *(c for c in BAND_COLUMNS if c in self.report)]:
            out[f"points_{col}"] = int(self.report[col].sum())
        out["polars"] = len(self.report)
        return out


#: A flapped dataset's cleaning report, per polar, below ``coordinate_section.separated_below_deg``: the angles asked
#: for there, those XFOIL did not converge, the kept points flagged as outliers and those kept unflagged. The band's
#: points are cleaned like all others (see :mod:`aerorom.data.cleaning`: the filter judges a polar along alpha, the
#: band's worst jumps are between one flap angle and the next), so these counts say how much of each split it is.
BAND_COLUMNS = ["band_requested", "band_not_converged", "band_outlier", "band_kept"]


def load_polar_table(job: xfoil.PolarJob) -> pd.DataFrame:
    """One raw polar as rows of the processed schema (before cleaning), checked against its job.

    A NACA label's geometry is its code's; a coordinate section's is its contour's own
    (:func:`aerorom.data.coordinates.section_shape`, the unflapped section) and its airfoil column the file's label.
    A flapped job's rows also carry its ``flap_deg``.
    """
    raw = parse_polar(job.out_path)
    check_raw(job, raw, hint="regenerate the raw data with `aerorom-data dataset.overwrite=true`")
    try:
        label, (camber, camber_pos, thickness) = job.airfoil, naca4_params(job.airfoil)
    except ValueError:
        label = coordinates.section_name(job.airfoil)
        camber, camber_pos, thickness = coordinates.section_shape(job.airfoil)
    section = {"airfoil": label, "camber": camber, "camber_pos": camber_pos, "thickness": thickness}
    if job.flap_deg is not None:
        section[FLAP_COLUMN] = float(job.flap_deg)
    values = {name: raw[column] for name, column in zip(POLAR_VALUES, POLAR_COLUMNS)}
    return pd.DataFrame({**section, "re": float(job.re), "ncrit": float(job.ncrit), **values})


def require_raw(spec: DatasetConfig, raw_dir: str | os.PathLike) -> list:
    """The spec's polar jobs whose raw file is absent; raises if more are missing than the spec tolerates, or if a
    present file is not the one ``aerorom-data`` recorded for the spec's XFOIL input (``manifest.json``).

    A polar cut at a row boundary or edited still parses: without its digest, its lost angles would be booked as
    not converged and the model trained on fewer points.
    """
    todo = jobs(spec, raw_dir)
    missing = [job for job in todo if not job.out_path.exists()]
    if len(missing) > spec.max_failed_polars:
        names = ", ".join(j.out_path.name for j in missing[:5]) + (" ..." if len(missing) > 5 else "")
        raise FileNotFoundError(
            f"{len(missing)} raw polar(s) missing in {Path(raw_dir)} ({names}), more than "
            f"dataset.max_failed_polars={spec.max_failed_polars}; run `aerorom-data` for "
            f"dataset '{spec.name}' first"
        )
    present = [job for job in todo if job not in missing]
    manifest = Path(raw_dir) / MANIFEST_NAME
    record = read_manifest(raw_dir)
    if present and not record:
        raise FileNotFoundError(
            f"{manifest} not found: the polars' digests are unknown; run `aerorom-data` for dataset '{spec.name}'"
        )
    fix = f"run `aerorom-data` for dataset '{spec.name}' to regenerate it"
    for job in present:
        entry = record.get(job.out_path.name)
        if entry is None:
            raise ValueError(f"{job.out_path}: not recorded in {manifest.name}; {fix}")
        if entry["input"] != xfoil.input_digest(job):
            raise ValueError(f"{job.out_path}: made from another XFOIL input than dataset '{spec.name}' asks; {fix}")
        if entry["output"] != file_digest(job.out_path):
            raise ValueError(
                f"{job.out_path}: differs from the polar XFOIL wrote (digest in {manifest.name}): truncated or "
                f"edited; {fix}"
            )
    return missing


def clean_all(spec: DatasetConfig, raw_dir: str | os.PathLike, seed: int) -> PrepareResult:
    """Parse, clean, flag and split every polar of ``spec`` (no files written)."""
    frames, rows = [], []
    todo = jobs(spec, raw_dir)
    missing = require_raw(spec, raw_dir)
    section = spec.coordinate_section
    for job in todo:
        head: dict = {"airfoil": job.airfoil}
        if section is not None:  # the section's label (not its file path) and the flap angle, as in the tables
            head = {"airfoil": section.label(), FLAP_COLUMN: float(job.flap_deg or 0.0)}
        row = {**head, "re": float(job.re), "ncrit": float(job.ncrit), "file": "", "requested": len(job.alphas)}
        if job in missing:
            row.update(parsed=0, not_converged=len(job.alphas), **dict.fromkeys(DROP_REASONS, 0))
            rows.append({**row, "outlier": 0, "kept": 0, "outlier_alphas": ""})
            if section is not None:
                nothing = pd.DataFrame({"alpha_deg": [], "outlier": []})
                rows[-1].update(_band_counts(job, np.ones(len(job.alphas), bool), nothing, section))
            continue
        raw = load_polar_table(job)
        kept, dropped = clean_polar(raw)
        kept["outlier"] = flag_outliers(kept, spec)
        frames.append(kept)
        converged = raw["alpha_deg"].dropna().round(6).unique()
        lost = np.array([np.min(np.abs(converged - a), initial=1.0) > 1e-3 for a in job.alphas], dtype=bool)
        row.update(file=job.out_path.name, parsed=len(raw), not_converged=int(lost.sum()), **dropped)
        rows.append(
            {
                **row,
                "outlier": int(kept["outlier"].sum()),
                "kept": int((~kept["outlier"]).sum()),
                "outlier_alphas": " ".join(f"{a:g}" for a in kept.loc[kept["outlier"], "alpha_deg"]),
            }
        )
        if section is not None:
            rows[-1].update(_band_counts(job, lost, kept, section))
    if not any(len(f) for f in frames):
        raise ValueError(f"no converged point in any polar of dataset '{spec.name}' under {Path(raw_dir)}")
    table = pd.concat([f for f in frames if len(f)], ignore_index=True)
    table["outlier"] = table["outlier"].astype(bool)
    table["split"] = assign_splits(table, spec, seed)
    # only a flapped dataset's tables carry flap_deg: the NACA datasets' tables stay byte for byte as they were
    keys = ["airfoil", FLAP_COLUMN, "re"] if section is not None else ["airfoil", "re"]
    table = table[FLAPPED_COLUMNS if section is not None else COLUMNS]
    report = pd.DataFrame(rows)
    split_of = table.groupby(keys)["split"].first().to_dict()
    polars = zip(*(report[k] for k in keys))
    report.insert(len(keys) + 1, "split", [split_of.get(p, "missing") for p in polars])  # after ncrit
    usable = table[~table["outlier"]]
    tables = {
        "all": table,
        **{s: usable[usable["split"] == s].reset_index(drop=True) for s in ("train", "val", "test")},
    }
    return PrepareResult(tables=tables, report=report)


def _band_counts(
    job: xfoil.PolarJob, lost: np.ndarray, kept: pd.DataFrame, section: CoordinateSectionConfig
) -> dict[str, int]:
    """:data:`BAND_COLUMNS` of one polar: its requested angles (``lost``: not converged), its cleaned rows."""
    band = np.asarray(job.alphas) < section.separated_below_deg
    in_band = kept["alpha_deg"].to_numpy(float) < section.separated_below_deg
    flagged = kept["outlier"].to_numpy(bool)
    return {
        "band_requested": int(band.sum()),
        "band_not_converged": int((band & lost).sum()),
        "band_outlier": int((in_band & flagged).sum()),
        "band_kept": int((in_band & ~flagged).sum()),
    }


def prepare(
    spec: DatasetConfig, raw_dir: str | os.PathLike, processed_dir: str | os.PathLike, seed: int
) -> PrepareResult:
    """Raw polars -> ``processed_dir/{all,train,val,test}.csv`` and ``cleaning_report.csv``, atomically."""
    result = clean_all(spec, raw_dir, seed)
    processed_dir = Path(processed_dir)
    for name, table in result.tables.items():
        write_csv(processed_dir / f"{name}.csv", table)
    write_csv(processed_dir / "cleaning_report.csv", result.report)
    return result

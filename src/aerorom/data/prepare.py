"""Prepare: raw XFOIL polars -> one cleaned, outlier-flagged, split table (``{all,train,val,test}.csv``)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from aerorom.data import xfoil
from aerorom.data.cleaning import DROP_REASONS, clean_polar, flag_outliers
from aerorom.data.generate import MANIFEST_NAME, check_raw, file_digest, read_manifest
from aerorom.data.naca import naca4_params
from aerorom.data.polars import POLAR_COLUMNS, parse_polar
from aerorom.data.spec import DatasetConfig, jobs
from aerorom.data.splits import assign_splits
from aerorom.data.tables import COLUMNS, POLAR_VALUES
from aerorom.io import write_csv


@dataclass
class PrepareResult:
    tables: dict[str, pd.DataFrame]  # all, train, val, test
    report: pd.DataFrame  # one row per polar: requested, converged, dropped per reason, outliers, kept, split

    @property
    def summary(self) -> dict[str, int]:
        out = {f"points_{name}": len(t) for name, t in self.tables.items()}
        for col in ["not_converged", *DROP_REASONS, "outlier"]:
            out[f"points_{col}"] = int(self.report[col].sum())
        out["polars"] = len(self.report)
        return out


def load_polar_table(job: xfoil.PolarJob) -> pd.DataFrame:
    """One raw polar as rows of the processed schema (before cleaning), checked against its job."""
    raw = parse_polar(job.out_path)
    check_raw(job, raw, hint="regenerate the raw data with `aerorom-data dataset.overwrite=true`")
    camber, camber_pos, thickness = naca4_params(job.airfoil)
    section = {"airfoil": job.airfoil, "camber": camber, "camber_pos": camber_pos, "thickness": thickness}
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
    for job in todo:
        row = {"airfoil": job.airfoil, "re": float(job.re), "ncrit": float(job.ncrit), "file": ""}
        row["requested"] = len(job.alphas)
        if job in missing:
            row.update(parsed=0, not_converged=len(job.alphas), **dict.fromkeys(DROP_REASONS, 0))
            rows.append({**row, "outlier": 0, "kept": 0, "outlier_alphas": ""})
            continue
        raw = load_polar_table(job)
        kept, dropped = clean_polar(raw)
        kept["outlier"] = flag_outliers(kept, spec)
        frames.append(kept)
        converged = raw["alpha_deg"].dropna().round(6).unique()
        not_converged = sum(1 for a in job.alphas if np.min(np.abs(converged - a), initial=1.0) > 1e-3)
        row.update(file=job.out_path.name, parsed=len(raw), not_converged=int(not_converged), **dropped)
        rows.append(
            {
                **row,
                "outlier": int(kept["outlier"].sum()),
                "kept": int((~kept["outlier"]).sum()),
                "outlier_alphas": " ".join(f"{a:g}" for a in kept.loc[kept["outlier"], "alpha_deg"]),
            }
        )
    if not any(len(f) for f in frames):
        raise ValueError(f"no converged point in any polar of dataset '{spec.name}' under {Path(raw_dir)}")
    table = pd.concat([f for f in frames if len(f)], ignore_index=True)
    table["outlier"] = table["outlier"].astype(bool)
    table["split"] = assign_splits(table, spec, seed)
    table = table[COLUMNS]
    report = pd.DataFrame(rows)
    split_of = table.groupby(["airfoil", "re"])["split"].first().to_dict()
    report.insert(3, "split", [split_of.get((a, r), "missing") for a, r in zip(report["airfoil"], report["re"])])
    usable = table[~table["outlier"]]
    tables = {
        "all": table,
        **{s: usable[usable["split"] == s].reset_index(drop=True) for s in ("train", "val", "test")},
    }
    return PrepareResult(tables=tables, report=report)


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

"""Generation: run XFOIL for every polar of a spec, re-running only polars whose XFOIL input changed."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from aerorom.data import xfoil
from aerorom.data.polars import PolarFormatError, parse_polar
from aerorom.data.spec import DatasetConfig, jobs
from aerorom.io import write_json

#: Beside the raw polars: per polar file, the digest of the XFOIL input that produced it and of the file XFOIL wrote
#: (see :func:`generate`; :func:`aerorom.data.prepare.require_raw` refuses a polar that no longer matches).
MANIFEST_NAME = "manifest.json"
_RE_TOLERANCE = 5e-3  # XFOIL prints Re with 4 significant digits


@dataclass
class GenerateResult:
    paths: list[Path]  # every raw polar of the spec, in job order
    results: list[xfoil.PolarResult]  # the polars actually run now (others already existed)
    failures: list[tuple[xfoil.PolarJob, xfoil.XfoilError]] = field(default_factory=list)  # tolerated ones

    @property
    def summary(self) -> dict[str, float]:
        points = sum(len(r.job.alphas) for r in self.results)
        solve_s = [t for r in self.results for t in r.run.point_seconds.values()]
        out: dict[str, float] = {
            "polars_total": len(self.paths),
            "polars_run": len(self.results),
            "polars_skipped": len(self.paths) - len(self.results) - len(self.failures),
            "polars_failed": len(self.failures),
            "points_requested_run": points,
            "points_not_converged_run": sum(len(r.run.failed) for r in self.results),
            "points_abandoned_run": sum(len(r.run.skipped) for r in self.results),
        }
        if points:
            xfoil_s = sum(r.seconds for r in self.results)
            out["xfoil_seconds_total"] = xfoil_s
            out["xfoil_seconds_per_point"] = xfoil_s / points  # whole processes, start-up included
            out["xfoil_solve_seconds_per_point"] = sum(solve_s) / len(solve_s)  # ALFA to prompt, per attempt
        return out


def generate(spec: DatasetConfig, raw_dir: str | os.PathLike, progress: bool = True) -> GenerateResult:
    """Run XFOIL for every polar of ``spec`` into ``raw_dir``, skipping polars that are already up to date.

    ``raw_dir/manifest.json`` records, per polar file, the SHA-256 of the XFOIL input that produced it and of the
    file itself. A polar is re-run when its input changed (angles, Ncrit, ITER...), when its file differs from the
    one recorded (truncated, edited: a polar cut at a row boundary still parses, so only its digest tells), when it
    has no record, or always with ``spec.overwrite``. A kept file must also still match the spec in its header,
    otherwise this fails and says to re-run with ``dataset.overwrite=true``. Polar files of this dataset that the
    spec no longer lists are removed, so the directory always holds exactly the spec's polars. Up to
    ``spec.max_failed_polars`` XFOIL failures are tolerated (wide families contain sections XFOIL cannot solve at
    low Re); their raw file is absent afterwards and :func:`prepare` reports them as missing. The polars run where
    ``spec.engine`` says (:func:`run_jobs`); the engine is not part of any polar's input.
    """
    raw_dir = Path(raw_dir)
    todo = jobs(spec, raw_dir)
    record = read_manifest(raw_dir)
    pending = []
    for job in todo:
        entry = record.get(job.out_path.name, {})
        up_to_date = job.out_path.exists() and entry.get("input") == xfoil.input_digest(job)
        if up_to_date and entry.get("output") != file_digest(job.out_path):
            print(f"regenerating {job.out_path}: it differs from the polar XFOIL wrote (truncated or edited)")
            up_to_date = False
        if up_to_date and not spec.overwrite:
            hint = "re-run with dataset.overwrite=true to regenerate it"
            try:
                existing = parse_polar(job.out_path)
            except PolarFormatError as exc:
                raise PolarFormatError(exc.path, exc.line, f"{exc.problem}; {hint}") from None
            check_raw(job, existing, hint=hint)
        else:
            pending.append(job)
    try:
        results, failures = run_jobs(spec, pending, progress), []
    except xfoil.XfoilBatchError as err:
        if len(err.failures) > spec.max_failed_polars:
            raise
        results, failures = err.results, err.failures
        for job, _ in failures:
            job.out_path.unlink(missing_ok=True)  # an old file would no longer match this run
    wanted = {j.out_path.name for j in todo}
    for orphan in sorted(raw_dir.glob("*.pol")):
        if orphan.name not in wanted:
            print(f"removing {orphan}: not a polar of dataset '{spec.name}' any more")
            orphan.unlink()
    done = [j for j in todo if j.out_path.exists()]  # their XFOIL input and file digests, as the files are now
    entries = {j.out_path.name: {"input": xfoil.input_digest(j), "output": file_digest(j.out_path)} for j in done}
    write_json(raw_dir / MANIFEST_NAME, entries)
    return GenerateResult(paths=[j.out_path for j in todo], results=results, failures=failures)


def run_jobs(spec: DatasetConfig, jobs: list[xfoil.PolarJob], progress: bool = True) -> list[xfoil.PolarResult]:
    """Run ``jobs`` on ``spec.engine``: the local thread pool (default) or a Dask cluster (same bytes either way)."""
    engine = spec.engine
    if engine.kind == "dask" and jobs:
        from aerorom.data import distributed

        workers = engine.workers or spec.workers or None
        return distributed.run_polars(jobs, engine.address, workers, progress, engine.timeout_s)
    return xfoil.run_polars(jobs, workers=spec.workers or None, progress=progress)


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def read_manifest(raw_dir: str | os.PathLike) -> dict[str, dict[str, str]]:
    """``raw_dir/manifest.json`` as {polar file: {"input": digest, "output": digest}}; {} if there is none."""
    path = Path(raw_dir) / MANIFEST_NAME
    if not path.exists():
        return {}
    try:
        record = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(
            f"{path}, line {exc.lineno}: not valid JSON ({exc.msg}); delete it to regenerate "
            f"every polar of this dataset"
        ) from None
    if not isinstance(record, dict) or not all(
        isinstance(e, dict) and isinstance(e.get("input"), str) and isinstance(e.get("output"), str)
        for e in record.values()
    ):
        raise ValueError(
            f"{path}: expected a JSON object {{polar file: {{'input': digest, 'output': digest}}}}; delete it to "
            f"regenerate every polar of this dataset"
        )
    return record


def check_raw(job: xfoil.PolarJob, frame: pd.DataFrame, hint: str) -> None:
    meta = frame.attrs
    problems = []
    label = xfoil._airfoil_label(job.airfoil)  # a coordinate section's job may name its file: XFOIL prints the label
    if meta["airfoil"].replace(" ", "").upper() != label.upper():
        problems.append(f"airfoil {meta['airfoil']!r} != {label!r}")
    if abs(meta["re"] - job.re) > _RE_TOLERANCE * job.re:
        problems.append(f"Re {meta['re']:.4g} != {job.re:.4g}")
    if abs(meta["ncrit"] - job.ncrit) > 1e-3:
        problems.append(f"Ncrit {meta['ncrit']:g} != {job.ncrit:g}")
    grid = np.asarray(job.alphas)
    off = [a for a in frame["alpha"].dropna() if np.min(np.abs(grid - a)) > 1e-3]
    if off:
        problems.append(f"angles {off[:5]} are not on the requested grid")
    if problems:
        raise ValueError(f"{job.out_path} does not match the dataset spec: {'; '.join(problems)}; {hint}")

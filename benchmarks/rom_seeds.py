"""Seed spread of a PI-ROM configuration: test metrics per seed, mean +- std, and the seed ensemble beside them.

    python benchmarks/rom_seeds.py --ensemble models/wing [--data data/processed/wing] [--out metrics/seeds/wing.json]
    python benchmarks/rom_seeds.py --train --model wing --seeds 42,43,44,45,46 [--data ...] [--out ...]

``--ensemble`` scores the members of a trained seed ensemble (aerorom-train model=wing) one by one and then the
ensemble; ``--train`` fits the model config (conf/model/<model>.yaml) once per seed, single-threaded, one at a time.
Prints the table and writes it as JSON (per seed, mean, std, ensemble). The test split is only scored, never used
for a choice.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from aerorom.data.tables import read_table
from aerorom.rom import evaluation as ev
from aerorom.rom.ensemble import PIROMEnsemble, load_model

ROOT = Path(__file__).resolve().parents[1]
KEYS = (
    "test_cl_mae",
    "test_cd_mae",
    "test_cl_r2",
    "test_cd_r2",
    "test_cl_max_abs",
    "test_cd_max_abs",
    "val_cl_mae",
    "val_cd_mae",
    "val_objective",
)


def _model_config(name: str) -> dict:
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from aerorom.apps import conf_dir

    with initialize_config_dir(config_dir=conf_dir(), version_base=None):
        cfg = compose("config", overrides=[f"model={name}", "tracking=none"])
    out = OmegaConf.to_container(cfg.model, resolve=True)
    assert isinstance(out, dict)
    return out


def _row(rom, test, val) -> dict[str, float]:
    """Test metrics; val metrics of the held-out fit when the model was refitted on train+val (then val is training
    data for the deployed weights), otherwise scored here."""
    row = ev.evaluate(rom, test)
    if "val_objective" in rom.metrics:
        row.update({k: v for k, v in rom.metrics.items() if k.startswith("val_")})
    else:
        row.update(ev.evaluate(rom, val, prefix="val"))
        row["val_objective"] = row["val_cl_nmape"] + row["val_cd_nmape"]
    return {k: float(row[k]) for k in KEYS}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ensemble", type=Path, help="a trained seed-ensemble folder to score member by member")
    parser.add_argument("--train", action="store_true", help="fit --model once per seed instead")
    parser.add_argument("--model", default="wing")
    parser.add_argument("--seeds", default="42,43,44,45,46")
    parser.add_argument("--data", type=Path, default=ROOT / "data" / "processed" / "wing")
    parser.add_argument("--out", type=Path, default=ROOT / "metrics" / "seeds" / "wing.json")
    args = parser.parse_args()

    import torch

    torch.set_num_threads(1)
    test, val = read_table(args.data, "test"), read_table(args.data, "val")
    rows: dict[str, dict[str, float]] = {}
    wall: list[float] = []
    if args.train:
        from aerorom.rom.train import fit_pirom

        cfg = _model_config(args.model)
        cfg["ensemble_size"] = 1
        train = read_table(args.data, "train")
        members = []
        for seed in (int(s) for s in args.seeds.split(",")):
            t0 = time.perf_counter()
            rom, _ = fit_pirom(train, val, cfg, seed=seed, progress=False)
            wall.append(time.perf_counter() - t0)
            members.append(rom)
            rows[str(seed)] = _row(rom, test, val)
            print(f"seed {seed}: {wall[-1]:.0f} s", flush=True)
        ensemble = PIROMEnsemble(members, [int(s) for s in args.seeds.split(",")])
        ensemble.metrics = {  # held-out val figures, averaged (refitted members have seen val)
            k: float(np.mean([m.metrics[k] for m in members])) for k in members[0].metrics if k.startswith("val_")
        }
    else:
        if args.ensemble is None:
            parser.error("give --ensemble <folder> or --train")
        loaded = load_model(args.ensemble)
        if not isinstance(loaded, PIROMEnsemble):
            parser.error(f"{args.ensemble} is a single PIROM, not a seed ensemble")
        ensemble = loaded
        for seed, member in zip(ensemble.seeds, ensemble.members):
            rows[str(seed)] = _row(member, test, val)
    table = np.array([[r[k] for k in KEYS] for r in rows.values()])
    mean, std = table.mean(axis=0), table.std(axis=0, ddof=1) if len(table) > 1 else np.zeros(len(KEYS))
    ens = _row(ensemble, test, val)  # with refitted members: val_* are the members' held-out means
    header = f"{'seed':>10} " + " ".join(f"{k:>16}" for k in KEYS)
    print(header)
    for seed, r in rows.items():
        print(f"{seed:>10} " + " ".join(f"{r[k]:16.6g}" for k in KEYS))
    print(f"{'mean':>10} " + " ".join(f"{v:16.6g}" for v in mean))
    print(f"{'std':>10} " + " ".join(f"{v:16.6g}" for v in std))
    print(f"{'ensemble':>10} " + " ".join(f"{ens[k]:16.6g}" for k in KEYS))
    out = {
        "model": args.model if args.train else str(args.ensemble),
        "seeds": rows,
        "mean": dict(zip(KEYS, map(float, mean))),
        "std": dict(zip(KEYS, map(float, std))),
        "ensemble": ens,
        "train_wall_s": wall,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2, sort_keys=True) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

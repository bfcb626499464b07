"""Helpers of the data tests (no tests here): text files, leftover listings and stand-ins for a failing XFOIL."""

from __future__ import annotations

import stat
from pathlib import Path


def write(tmp_path: Path, text: str, name: str = "broken.pol") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def leftovers(directory: Path) -> list[str]:
    """The names in ``directory`` (hidden and temporary files included), sorted; [] if it does not exist."""
    return sorted(p.name for p in directory.iterdir()) if directory.exists() else []


def fake_xfoil(tmp_path: Path, body: str) -> Path:
    """A shell script standing in for a *failing* XFOIL (the failure is what these tests provoke)."""
    script = tmp_path / "bin" / "xfoil"
    script.parent.mkdir(parents=True, exist_ok=True)
    script.write_text("#!/bin/sh\n" + body + "\n")
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return script


# Answers every command with a prompt, like XFOIL, but never finishes an angle of attack.
HANGS_ON_ALFA = """printf ' XFOIL   c>  '
while read line; do
  case "$line" in ALFA*) echo "   a = $line"; sleep 30;; esac
  printf '\\n.OPERva   c>  '
done"""
# Plays XFOIL's prompts until QUIT, then exits normally without having written a polar.
NEVER_WRITES = """printf ' XFOIL   c>  '
while read line; do [ "$line" = QUIT ] && exit 0; printf '\\n XFOIL   c>  '; done"""

"""Atomic file output: a reader never sees a half-written file, and a crash never leaves one behind.

A target that is a symbolic link is written through it: the link's target is replaced atomically and the link
stays. A write that fails because its file system is full raises ``OSError(ENOSPC)`` naming the target, whatever
the writer raised (torch's serializer reports a full disk as a position mismatch, without errno).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

#: Free space below which a failed write is taken for a full file system [bytes]: a write that ran out of space
#: leaves less than a block free, some file systems a few blocks
FULL_BELOW_BYTES = 64 << 10


def _through_links(target: str | os.PathLike) -> Path:
    """``target``, or where it points if it is a symbolic link (so the link survives the write)."""
    target = Path(target)
    return target.resolve() if target.is_symlink() else target


def disk_full(path: str | os.PathLike) -> bool:
    """Whether the file system holding ``path`` has (almost) no space or no inodes left for this user."""
    try:
        st = os.statvfs(path)
    except OSError:
        return False
    root = os.geteuid() == 0  # root may use the blocks reserved for it
    blocks, inodes = (st.f_bfree, st.f_ffree) if root else (st.f_bavail, st.f_favail)
    return blocks * st.f_frsize < FULL_BELOW_BYTES or (st.f_files > 0 and inodes == 0)


@contextmanager
def _space_named(target: Path) -> Iterator[None]:
    """Inside the block, a failure for want of space raises ``OSError(ENOSPC)`` naming ``target``. Use it before
    the partial output is removed: that output holds the space."""
    try:
        yield
    except Exception as exc:
        if not ((isinstance(exc, OSError) and exc.errno == errno.ENOSPC) or disk_full(target.parent)):
            raise
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(target)) from exc


@contextmanager
def atomic_path(target: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; move it over ``target`` only if the block succeeds."""
    target = _through_links(target)
    with _space_named(target):
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.close(fd)
    tmp_path = Path(tmp)
    try:
        with _space_named(target):
            os.chmod(tmp_path, 0o666 & ~umask())  # mkstemp makes 0600; outputs should get the user's usual mode
            yield tmp_path
            os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


# renameat2(2)'s RENAME_EXCHANGE swaps two paths in one step (Linux >= 3.15, glibc >= 2.28)
_AT_FDCWD, _RENAME_EXCHANGE = -100, 2
_STAGING = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.(?:new|old)-[^.]+\.tmp$")


def _libc_renameat2():
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return fn


_RENAMEAT2 = _libc_renameat2()


def _exchange(a: Path, b: Path) -> bool:
    """Swap the two existing paths atomically; False where the system or file system cannot."""
    if _RENAMEAT2 is None:
        return False
    if _RENAMEAT2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def pid_alive(pid: int) -> bool:
    """True if a process ``pid`` exists on this machine (also one of another user)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove(path: Path) -> None:
    """Remove a staging entry: a folder with its contents, a file or a link (never what a link points to)."""
    if path.is_symlink() or not path.is_dir():
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path, ignore_errors=True)


def _remove_stale_staging(target: Path) -> None:
    """Staging entries of ``target`` left by a process that was killed mid-write (theirs name their pid)."""
    for path in target.parent.glob(f".{target.name}.*.tmp"):
        match = _STAGING.match(path.name)
        if match and match["name"] == target.name and not pid_alive(int(match["pid"])):
            _remove(path)


@contextmanager
def atomic_folder(target: str | os.PathLike) -> Iterator[Path]:
    """Yield an empty folder beside ``target``; if the block succeeds it replaces ``target`` in one step.

    A reader sees the old folder or the new one, never a mix and never none: the two are swapped with
    ``renameat2(RENAME_EXCHANGE)`` where the system has it (else: old moved aside, new moved in, a moment without
    ``target``). A failed block leaves ``target`` as it was; the folders of a writer killed mid-way are removed by
    the next write of the same target. A ``target`` that is a link to a folder is saved into the folder it points
    to (swapped beside it), so the link keeps pointing at the current contents.
    """
    if Path(target).is_symlink():
        _remove_stale_staging(Path(target))  # left beside the link by a writer that replaced links
    target = _through_links(target)
    with _space_named(target):
        target.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale_staging(target)
        work = Path(tempfile.mkdtemp(prefix=f".{target.name}.{os.getpid()}.new-", suffix=".tmp", dir=target.parent))
    try:
        with _space_named(target):
            os.chmod(work, 0o777 & ~umask())  # mkdtemp makes 0700; the folder gets the user's usual mode
            yield work
            if not target.exists():
                os.replace(work, target)
            elif _exchange(work, target):
                _remove(work)  # now holds the old folder
            else:
                old = Path(
                    tempfile.mkdtemp(prefix=f".{target.name}.{os.getpid()}.old-", suffix=".tmp", dir=target.parent)
                )
                os.replace(target, old / target.name)
                os.replace(work, target)
                _remove(old)
    finally:
        if work.exists() or work.is_symlink():
            _remove(work)


def claim_numbered_folder(parent: str | os.PathLike, first: int) -> str:
    """Create the first folder ``parent/<n>`` with ``n >= first`` that does not exist yet; returns its name ``n``.

    ``os.mkdir`` either creates the folder or fails, so callers at the same time (the parallel jobs of one sweep) or
    after one another (a sweep resumed into the same folder as the one it continues) never share a folder: a job
    numbered 0 by a resumed sweep lands after the earlier sweep's folders instead of writing over its trial 0.
    """
    parent = Path(parent)
    parent.mkdir(parents=True, exist_ok=True)
    n = int(first)
    while True:
        try:
            (parent / str(n)).mkdir()
            return str(n)
        except FileExistsError:
            n += 1


def umask() -> int:
    """The process's file-creation mask (read without changing it for longer than the call)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(target: str | os.PathLike, text: str) -> Path:
    with atomic_path(target) as tmp:
        tmp.write_text(text)
    return Path(target)


def write_json(target: str | os.PathLike, obj: Any) -> Path:
    return write_text(target, json.dumps(obj, indent=2, sort_keys=True, default=_json_default) + "\n")


def write_csv(target: str | os.PathLike, frame, **kwargs) -> Path:
    """Write a pandas DataFrame as CSV atomically (index off unless asked)."""
    kwargs.setdefault("index", False)
    with atomic_path(target) as tmp:
        frame.to_csv(tmp, **kwargs)
    return Path(target)


def save_figure(target: str | os.PathLike, fig, **kwargs) -> Path:
    """Save a matplotlib figure atomically, keeping the file extension so the format is inferred."""
    target = Path(target)
    kwargs.setdefault("dpi", 120)
    kwargs.setdefault("bbox_inches", "tight")
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=target.suffix.lstrip(".") or "png", **kwargs)
    return target


def _json_default(value: Any):
    # NumPy scalars and arrays appear in metrics; JSON has no notion of them.
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:
        return value.item()
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")

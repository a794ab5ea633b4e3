"""The lock of a run folder: one process writes a run folder at a time.

The lock is the file ``.gridfold.lock`` in the folder, holding the owner's pid, host and the
process's start time (from ``/proc``, so that a reused pid is not taken for the owner). It is
created atomically (a hard link of a complete temporary file, which fails if the lock
exists), so there is never a lock without its owner. A lock whose owner is no longer running
on this host is stale and taken over; a lock of another host cannot be checked and is
respected.
"""

from __future__ import annotations

import json
import os
import socket
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

LOCK_FILE = ".gridfold.lock"


class FolderLockedError(RuntimeError):
    """Another process is writing to the run folder."""


def _start_time(pid: int) -> str | None:
    """The start time of process ``pid`` (field 22 of ``/proc/PID/stat``), None if unknown."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[-1].split()[19]


def _alive(owner: dict) -> bool:
    """Whether the process recorded in a lock of this host still runs."""
    pid = owner.get("pid")
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it runs, as another user
        return True
    recorded, now = owner.get("started"), _start_time(pid)
    return recorded is None or now is None or recorded == now


def _owner() -> dict:
    pid = os.getpid()
    return {"pid": pid, "host": socket.gethostname(), "started": _start_time(pid)}


def _read(path: Path) -> dict | None:
    try:
        owner = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {}  # unreadable: no owner to respect
    return owner if isinstance(owner, dict) else {}


def acquire(folder) -> Path:
    """Create the lock of ``folder`` (created if need be), taking over a stale one.

    Raises
    ------
    FolderLockedError
        If a running process (or one on another host) holds it.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_FILE
    me = _owner()
    fd, tmp = tempfile.mkstemp(prefix=f"{LOCK_FILE}.", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            json.dump(me, handle)
        for _ in range(3):
            try:
                os.link(tmp, path)
                return path
            except FileExistsError:
                pass
            owner = _read(path)
            if owner is None:  # released meanwhile
                continue
            host = owner.get("host")
            if host not in (None, me["host"]) or (host == me["host"] and _alive(owner)):
                msg = (
                    f"{folder} is in use by process {owner.get('pid')} on {host} (lock file "
                    f"{path}); wait for it to finish, or delete the lock file if that "
                    "process is gone"
                )
                raise FolderLockedError(msg)
            path.unlink(missing_ok=True)  # stale: its owner is gone
        msg = f"could not take the lock {path}: other processes keep taking it"
        raise FolderLockedError(msg)
    finally:
        Path(tmp).unlink(missing_ok=True)


def release(path) -> None:
    """Remove the lock at ``path`` if this process holds it."""
    path = Path(path)
    owner = _read(path)
    if owner is not None and owner.get("pid") == os.getpid():
        path.unlink(missing_ok=True)


@contextmanager
def folder_lock(folder) -> Iterator[Path]:
    """Hold the lock of ``folder`` for the block (released on errors and Ctrl-C too)."""
    path = acquire(folder)
    try:
        yield path
    finally:
        release(path)

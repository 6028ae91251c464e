"""One process per output folder: a lock file ``.NAME.lock`` beside the folder ``NAME``, holding
the owner's process id. A second ``swarm-mj run`` or ``sweep`` given the same ``--out`` refuses
at once; a lock left by a killed process (its pid no longer runs) is taken over."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


class OutputBusy(ValueError):
    """Another live process is writing to the same output folder."""


def lock_path(out: Path) -> Path:
    return out.parent / f".{out.name}.lock"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextmanager
def output_lock(out: Path) -> Iterator[None]:
    """Hold the lock of output folder ``out`` for the block; OutputBusy if a live process has it."""
    path = lock_path(Path(out))
    path.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):  # a second try after removing a dead owner's lock
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            break
        except FileExistsError:
            try:
                owner = int(path.read_text().strip() or "0")
            except (OSError, ValueError):
                owner = 0
            if owner and owner != os.getpid() and _alive(owner):
                raise OutputBusy(f"output folder {out} is in use by another swarm-mj process (pid {owner})") from None
            path.unlink(missing_ok=True)
    else:
        raise OutputBusy(f"output folder {out}: cannot take its lock {path}")
    try:
        os.write(fd, f"{os.getpid()}\n".encode())
        os.close(fd)
        yield
    finally:
        path.unlink(missing_ok=True)

"""Atomic file writes: a reader never sees a half-written file.

Every file the library writes (results, tables, HTML replays, figures) goes through a
temporary file next to its destination, flushed to disk and then renamed over it, so an
interrupted write (Ctrl-C, a full disk) leaves the old file intact and no partial one behind.
The new file gets the mode ``open()`` would give it (``0o666`` less the umask), not the
private ``0o600`` of ``mkstemp``.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def default_mode() -> int:
    """The mode ``open()`` gives a new file: ``0o666`` less the process's umask."""
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def _replace_with(path: Path, suffix: str, fill: Callable[[int, str], None]) -> Path:
    """Create a temporary file next to ``path``, let ``fill(fd, name)`` write it, make it
    durable with the default mode and rename it over ``path``; on any error remove it."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    try:
        fill(fd, tmp)
        os.chmod(tmp, default_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write(path: Path, data: bytes | str) -> Path:
    """Write ``data`` (text is UTF-8 encoded as is) to ``path`` atomically."""
    raw = data.encode("utf-8") if isinstance(data, str) else data

    def fill(fd: int, _: str) -> None:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())  # the data is on disk before the name points at it

    return _replace_with(path, ".tmp", fill)


def atomic_savefig(fig: Any, path: Path, **kwargs: Any) -> Path:
    """``fig.savefig(path)`` through a temporary file, so ``path`` is never half written."""

    def fill(fd: int, tmp: str) -> None:
        os.close(fd)
        fig.savefig(tmp, format=path.suffix.lstrip("."), **kwargs)

    return _replace_with(path, path.suffix, fill)

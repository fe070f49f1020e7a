"""Write a file so that a reader sees either the old file, the whole new one, or none.

Every file the project writes for another step to read goes through :func:`atomic_path`: the
content is written to a temporary sibling (same folder, so the rename cannot cross file
systems), flushed to disk, and renamed onto the target with :func:`os.replace`, which is atomic
on POSIX.  An exception or a signal during the write removes the temporary and leaves the target
as it was, so a partial file never appears under the real name.  A process killed by SIGKILL
can leave a hidden ``.<name>.<pid>-<token>.tmp``, never a file under the real name.

The HDF5 results add their completeness marker on top of this (:mod:`analysis.results`).
This module imports nothing of the project: every layer can use it.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "atomic_write_text", "atomic_write_bytes", "atomic_write_csv"]


def _fsync(path: Path) -> None:
    """Flush ``path``'s data to disk, so that the rename never lands before the content."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary sibling of ``path`` to write; renamed onto ``path`` only if the block succeeds.

    Parameters
    ----------
    path : path
        The target; its folder is created if missing.

    Yields
    ------
    Path
        The temporary file's path (not yet existing): write it completely inside the block.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")
    try:
        yield tmp
        _fsync(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_csv(frame, path: str | Path) -> None:
    """Write a DataFrame to CSV atomically, floats with 17 significant digits (exact round trip)."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, float_format="%.17g")

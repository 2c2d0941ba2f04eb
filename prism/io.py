"""Durable file writes shared by every stage: write a temporary file, then atomically replace."""
from __future__ import annotations

import json
import os
import sys
import tempfile
from contextlib import contextmanager, suppress
from pathlib import Path


_UMASK = os.umask(0o022)
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | Path):
    """A temporary path beside ``path`` (same suffix, for writers that pick a format from it) that
    replaces ``path`` when the block ends without an error; removed when the block fails. A reader (or
    a crash) sees the old file or the new one, never half of it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)    # mkstemp makes it private; the result gets a plain file's mode
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with suppress(OSError):
            os.unlink(tmp)
        raise


@contextmanager
def atomic_file(path: str | Path, mode: str = "w", durable: bool = False, **open_kwargs):
    """A file object whose content replaces ``path`` when the block ends without an error (see
    :func:`atomic_path`). ``durable`` also flushes it to disk before the swap, for files a resume
    depends on."""
    with atomic_path(path) as tmp, open(tmp, mode, **open_kwargs) as f:
        yield f
        if durable:
            f.flush()
            os.fsync(f.fileno())


def write_json_atomic(path: str | Path, obj) -> Path:
    """JSON to ``path`` so that a reader (or a crash) never sees a half-written file."""
    with atomic_file(path) as f:
        f.write(json.dumps(obj, indent=2, default=_default))
    return Path(path)


def progress_mininterval() -> float:
    """tqdm refresh interval: live on a terminal, a line every 30 s in logs and CI output."""
    return 0.1 if sys.stderr.isatty() else 30.0


def _default(x):
    try:
        return float(x)          # numpy scalars
    except (TypeError, ValueError):
        return str(x)            # paths and anything else printable


def write_npz_atomic(path: str | Path, arrays: dict) -> Path:
    """A numpy ``.npz`` archive to ``path``, atomically."""
    import numpy as np
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, path)
    return path

"""Durable file writes shared by every stage: write a temporary file, then atomically replace."""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path


def write_json_atomic(path: str | Path, obj) -> Path:
    """JSON to ``path`` so that a reader (or a crash) never sees a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, default=_default))
    os.replace(tmp, path)
    return path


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

"""Files that readers never see half-written."""
from __future__ import annotations

import os
from pathlib import Path


def write_atomic(path, text_or_bytes):
    """Write a file so that readers never see it half-written (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    mode = "wb" if isinstance(text_or_bytes, bytes) else "w"
    with open(tmp, mode) as fh:
        fh.write(text_or_bytes)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)

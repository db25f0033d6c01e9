"""The progress bar of long runs (tqdm, on stderr so that stdout keeps the results)."""
from __future__ import annotations

import sys


def progress_bar(total: int, enabled: bool, desc: str):
    """A tqdm bar over `total` cycles, or None when not enabled (or tqdm is missing)."""
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:          # tqdm is a dependency; stay usable without it
        return None
    return tqdm(total=total, desc=desc, unit="cycle", file=sys.stderr, leave=True,
                dynamic_ncols=True)

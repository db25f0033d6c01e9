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


def cycle_done(bar, on_cycle, cycle: int, change) -> None:
    """After cycle `cycle` (1-based) with periodicity change `change` [mmHg] (None after the
    first): the bar one step on, and the caller's on_cycle(cycle, change)."""
    if bar is not None:
        bar.update(1)
        bar.set_postfix_str("first cycle" if change is None else f"change {change:.3g} mmHg")
    if on_cycle is not None:
        on_cycle(cycle, change)

"""Checkpoints of a run: the whole state after a cycle, written atomically, to resume from.

One file, checkpoint.npz: the solver's evolving arrays (Solver.save_state), the last
cycle's samples (the periodicity measure compares with them), and a JSON record of the
network, the options that shape the solver and the sampling, and the run's counters.  A
resumed run rebuilds the solver from the recorded network and options, loads the arrays
and goes on: its results equal those of a run that was never stopped, bit for bit.
"""
from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from ..files import write_atomic

FORMAT = "vesselnet-checkpoint"
VERSION = 1


def write_checkpoint(path, state: dict, prev: np.ndarray, meta: dict) -> None:
    """Write state arrays, the last cycle's samples and meta to `path` (atomically)."""
    buf = io.BytesIO()
    record = {"format": FORMAT, "version": VERSION, **meta}
    np.savez(buf, prev=prev, meta=np.array(json.dumps(record)),
             **{f"state/{k}": v for k, v in state.items()})
    write_atomic(path, buf.getvalue())


def read_checkpoint(path) -> dict:
    """{"state": {name: array}, "prev": array, "meta": dict} of a checkpoint file; a
    ValueError naming the file when it is not one."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            state = {k.split("/", 1)[1]: z[k] for k in z.files if k.startswith("state/")}
            prev = z["prev"]
    except (OSError, KeyError, ValueError) as exc:
        raise ValueError(f"{path}: not a vesselnet checkpoint ({exc})") from None
    if meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise ValueError(f"{path}: not a vesselnet checkpoint of version {VERSION}")
    return {"state": state, "prev": prev, "meta": meta}


def check_resumable(ck: dict, network, options: dict, path) -> None:
    """ValueError unless the checkpoint was made by the same network and options."""
    m = ck["meta"]
    if m["network"] != network.to_dict():
        raise ValueError(f"{path}: the checkpoint was made with another network; resume with "
                         f"the network it records (vesselnet run --resume DIR)")
    diff = {k: (m["options"].get(k), v) for k, v in options.items() if m["options"].get(k) != v}
    if diff:
        k, (was, now) = next(iter(diff.items()))
        raise ValueError(f"{path}: the checkpoint was made with {k} = {was!r}, not {now!r}")

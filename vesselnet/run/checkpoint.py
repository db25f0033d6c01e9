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
from ..solver.timestep import CFL_LUMPED

FORMAT = "vesselnet-checkpoint"
# 2: the node solver's state grew (a junction's last head, the Newton's du/dA rows), so a
# checkpoint of 1 cannot continue bit for bit
VERSION = 2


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
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise ValueError(f"{path}: not a vesselnet checkpoint of version {VERSION}")
    for key, kind in META_FIELDS.items():
        if not isinstance(meta.get(key), kind) or isinstance(meta.get(key), bool) and kind is int:
            raise ValueError(f"{path}: the checkpoint's record lacks a valid {key!r} (edited or "
                             f"damaged; run again without --resume)")
    for name, arr in [("prev", prev), *state.items()]:
        if arr.dtype.kind not in "fiu" or arr.dtype.kind == "f" and not np.isfinite(arr).all():
            raise ValueError(f"{path}: the checkpoint's array {name!r} holds "
                             f"{'non-numbers' if arr.dtype.kind not in 'fiu' else 'NaN or infinity'}"
                             f" (edited or damaged; run again without --resume)")
    if meta["options"].get("cfl") is None:
        # made before 2026-12-18, when the CFL number was recorded only where it was given:
        # the run took that day's default, 0.9 on every network (now timestep.default_cfl)
        meta["options"]["cfl"] = CFL_LUMPED
    return {"state": state, "prev": prev, "meta": meta}


# the record's fields that a resumed run reads, and their types
META_FIELDS = {"network": dict, "options": dict, "cycles_done": int, "cycles_asked": int,
               "until_periodic": bool, "tol_mmHg": (int, float), "checkpoint_every": int,
               "history": list, "converged": bool, "steps": int, "wall_s": (int, float)}


def check_resumable(ck: dict, network: dict, options: dict, path) -> None:
    """ValueError unless the checkpoint was made by the same network (its self-contained
    description, Network.to_dict(self_contained=True)) and options."""
    m = ck["meta"]
    if m["network"] != network:
        raise ValueError(f"{path}: the checkpoint was made with another network; resume with "
                         f"the network it records (vesselnet run --resume DIR)")
    diff = {k: (m["options"].get(k), v) for k, v in options.items() if m["options"].get(k) != v}
    if diff:
        k, (was, now) = next(iter(diff.items()))
        raise ValueError(f"{path}: the checkpoint was made with {k} = {was!r}, not {now!r}")

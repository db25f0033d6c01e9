"""The files that ship with vesselnet: the bundled networks and the benchmark references.

In a checkout they are the top-level `networks/` folder (the source); an installed
package carries a copy in `vesselnet/networks/` (setup.py copies it into the wheel).
Networks are addressed by name (``adan56``, ``boileau_b2_carotid``) or by a path.
"""
from __future__ import annotations

from pathlib import Path

_HERE = Path(__file__).resolve().parent


def networks_dir() -> Path:
    """The folder of the bundled networks: the installed copy, else the checkout's."""
    for cand in (_HERE / "networks", _HERE.parent / "networks"):
        if cand.is_dir() and any(cand.glob("*.json")):
            return cand
    raise FileNotFoundError("the bundled networks are missing from this installation "
                            f"(looked in {_HERE / 'networks'} and {_HERE.parent / 'networks'})")


def network_names() -> list:
    """Names of the bundled networks (file names without .json)."""
    return sorted(p.stem for p in networks_dir().glob("*.json"))


def resolve_network(name_or_path) -> Path:
    """A network file: an existing file as it is, else a bundled network by name (with or
    without .json).  A name that is neither gives the path back unchanged, so that the
    loader reports it as missing."""
    p = Path(name_or_path)
    if p.is_file():                  # a folder of that name (its results, say) is not it
        return p
    if len(p.parts) == 1:
        try:
            cand = networks_dir() / (p.name if p.suffix == ".json" else p.name + ".json")
        except FileNotFoundError:
            return p
        if cand.exists():
            return cand
    return p


def reference_path(name: str) -> Path:
    """A bundled benchmark reference waveform (networks/reference/NAME.csv)."""
    return networks_dir() / "reference" / f"{name}.csv"

"""Fuzzing the network loader: mutated bundled networks either load, or fail with a
one-line NetworkError (a ValueError for what only the vessels' build can see); never
another exception.  A seeded generator of our own: reproducible, and counted."""
import copy
import json
import math
import random
import warnings
from pathlib import Path

import pytest

import vesselnet as vn

NETWORKS = Path(__file__).resolve().parents[1] / "networks"
FILES = ["boileau_b2_carotid.json", "boileau_b4_aortic_bifurcation.json", "boileau_b1_pulse.json",
         "thoracic_aorta_stented.json", "boileau_b4_aortic_bifurcation_sls.json", "matthys37.json",
         "circle_of_willis.json"]
ROUNDS = 3000
ODD_NUMBERS = [0, -1, -1e-300, 1e-300, 1e308, -1e308, math.nan, math.inf, -math.inf, 2 ** 63,
               1e9, 0.5, 7]
ODD_VALUES = [None, True, "", "x", [], {}, [1, 2], {"a": 1}, "nowhere"]


def _paths(node, prefix=()):
    """Every (container, key) of the description, to mutate in place."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in list(items):
        yield node, k
        yield from _paths(v, (*prefix, k))


def _mutate(data, rng):
    spots = list(_paths(data))
    parent, key = rng.choice(spots)
    kind = rng.randrange(7)
    if kind == 0 and isinstance(parent, dict):
        del parent[key]                                           # a field deleted
    elif kind == 1 and isinstance(parent, list):
        parent.insert(key, copy.deepcopy(parent[key]))            # an item duplicated
    elif kind == 2:
        parent[key] = rng.choice(ODD_VALUES)                      # retyped
    elif kind == 3:
        parent[key] = rng.choice(ODD_NUMBERS)                     # an odd number
    elif kind == 4 and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
        parent[key] = parent[key] * rng.choice([-1, 0, 1e-3, 1e3, 1e12])   # scaled: unit slips
    elif kind == 5 and isinstance(parent[key], str):
        parent[key] = parent[key] + "_broken"                     # a broken reference
    elif kind == 6 and isinstance(parent, dict):
        parent[rng.choice(["extra", "ncells", "dx", "R", "Rt", "static"])] = rng.choice(ODD_NUMBERS)
    else:
        parent[key] = rng.choice(ODD_NUMBERS + ODD_VALUES)


def _coupled():
    """A small version 2 network: Regazzoni's loop with a 1D aorta (vessel ends coupled to
    compartments by a diode valve and a draining RCR)."""
    d = json.loads((NETWORKS / "regazzoni2020.json").read_text())
    lp = d["lumped"]
    lp["compartments"] = [c for c in lp["compartments"] if c["id"] != "AR_SYS"]
    lp["elements"] = [e for e in lp["elements"] if e["id"] != "AR_SYS"]
    next(e for e in lp["elements"] if e["id"] == "AV").update(to="root", law="diode")
    d["vessels"] = [{"id": "aorta", "from": "root", "to": "out", "length": 0.3, "radius": 0.012,
                     "thickness": 1.5e-3, "wall": {"law": "elastic", "E": 4e5}, "ncells": 10}]
    d["outlets"] = [{"node": "out", "type": "rcr", "R1": 5e6, "R2": 9e7, "C": 1e-8, "to": "VEN_SYS"}]
    return d


def _fuzz(bases, rounds, seed):
    rng = random.Random(seed)
    names = sorted(bases)
    tried = ok = rejected = 0
    for _ in range(rounds):
        name = rng.choice(names)
        data = copy.deepcopy(bases[name])
        for _ in range(rng.choice([1, 1, 1, 2, 3])):
            _mutate(data, rng)
        tried += 1
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")            # plausibility warnings are fine
                net = vn.Network.from_dict(data, path=NETWORKS / name)
                vessels, _joins, _nodes = net.build_parts()
                for v in vessels:
                    v.build()
            ok += 1
        except ValueError as exc:                           # NetworkError is a ValueError
            msg = str(exc)
            assert msg and "\n" not in msg, f"{name}: multi-line message: {msg!r}"
            rejected += 1
        except Exception as exc:                            # anything else is a bug
            pytest.fail(f"{name}: {type(exc).__name__}: {exc}\n{json.dumps(data)[:2000]}")
    return tried, ok, rejected


# the fast tier tries a 24th of the mutations (the same seed: the first ones), --all all
TIERS = [pytest.param(1, id="fast"), pytest.param(24, id="full", marks=pytest.mark.slow)]


@pytest.mark.parametrize("share", TIERS)
def test_mutated_networks_load_or_fail_with_one_line(share):
    bases = {f: json.loads((NETWORKS / f).read_text()) for f in FILES}
    rounds = ROUNDS * share // 24
    tried, ok, rejected = _fuzz(bases, rounds, 20261215)
    print(f"fuzz: {tried} mutated networks, {ok} valid, {rejected} rejected with one line")
    assert tried == rounds and ok > rounds // 30 and rejected > rounds // 3


@pytest.mark.parametrize("share", TIERS)
def test_mutated_lumped_networks_load_or_fail_with_one_line(share):
    """The same for version 2 networks: a pure 0D loop and a 1D-0D coupled one."""
    bases = {"regazzoni2020.json": json.loads((NETWORKS / "regazzoni2020.json").read_text()),
             "coupled.json": _coupled()}
    rounds = 2000 * share // 24
    tried, ok, rejected = _fuzz(bases, rounds, 20261216)
    print(f"fuzz (lumped): {tried} mutated networks, {ok} valid, {rejected} rejected with one line")
    assert tried == rounds and ok > rounds // 20 and rejected > rounds // 4

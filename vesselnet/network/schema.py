"""The JSON schema of the network format (versions 1 and 2) and its check (jsonschema), so
that the structural rules read as data.  Version 2 adds the `lumped` section (0D
compartments and elements, a heart, a closed loop) and outlets that drain into a
compartment; every version 1 file is a valid version 2 file.  docs/network-format.md documents it field by field."""
from __future__ import annotations

import math

from ..names import NAME_PATTERN, NAME_RULE, is_name, shown
from .errors import NetworkError, where

FORMAT = "vesselnet-network"
VERSION = 2
VERSIONS = (1, 2)

_num = {"type": "number"}
# every user-given name follows one rule (vesselnet/names.py); nodes may also be integers
_name = {"type": "string", "pattern": NAME_PATTERN}
_node = {"type": ["string", "integer"], "pattern": NAME_PATTERN}
_pos = {"type": "number", "exclusiveMinimum": 0}
_nonneg = {"type": "number", "minimum": 0}
_wall_schema = {
    "type": "object",
    "required": ["law"],
    "properties": {
        "law": {"enum": ["elastic", "sls", "kelvin_voigt", "maxwell", "second_order"]},
        "E": _pos, "E0": _pos, "Einf": _nonneg, "tau_r": _nonneg, "eta": _nonneg,
        "ratio": {"type": "number", "exclusiveMinimum": 1},
    },
    "additionalProperties": False,
}
_stiffness_schema = {
    "type": "object",
    "properties": {"beta": _pos, "K": _pos, "c0": _pos,
                   "olufsen": {"type": "object", "required": ["k1", "k2", "k3"],
                               "properties": {"k1": _nonneg, "k2": _num, "k3": _nonneg},
                               "additionalProperties": False}},
    "minProperties": 1, "maxProperties": 1, "additionalProperties": False,
}
_waveform_schema = {
    "type": "object",
    "properties": {
        "t": {"type": "array", "items": _num, "minItems": 1},
        "q": {"type": "array", "items": _num, "minItems": 1},
        "p": {"type": "array", "items": _num, "minItems": 1},
        "file": {"type": "string"},
        "fourier": {
            "type": "object", "required": ["a0"],
            "properties": {"a0": _num, "a": {"type": "array", "items": _num},
                           "b": {"type": "array", "items": _num}},
            "additionalProperties": False},
        "t_unit": {"enum": ["s", "ms"]},
        "q_unit": {"enum": ["m3/s", "mL/s", "L/min"]},
        "p_unit": {"enum": ["Pa", "mmHg"]},
        "scale": _num,
        "interpolation": {"enum": ["linear", "pchip", "spline"]},
    },
    "additionalProperties": False,
}
_lumped_schema = {
    "type": "object",
    "required": ["compartments"],
    "properties": {
        "units": {"enum": ["SI", "mmHg-mL"]},
        "period": _pos,
        "closed": {"type": "boolean"},
        "compartments": {
            "type": "array", "minItems": 1,
            "items": {
                "type": "object", "required": ["id", "type"],
                "properties": {
                    "id": _name,
                    "type": {"enum": ["compliance", "chamber"]},
                    "C": _num, "V0": _num, "V": _num, "p": _num,
                    "EA": _num, "EB": _num, "tC": _num, "TC": _num, "TR": _num,
                    "comment": {"type": "string"},
                },
                "additionalProperties": False,
            },
        },
        "elements": {
            "type": "array",
            "items": {
                "type": "object", "required": ["id", "type", "from", "to"],
                "properties": {
                    "id": _name,
                    "type": {"enum": ["resistor", "rl", "valve", "link"]},
                    "from": _name,
                    "to": _name,
                    "R": _num, "L": _num, "Rmin": _num, "Rmax": _num, "Q": _num, "B": _num,
                    "one_way": {"type": "boolean"},
                    "law": {"enum": ["smooth", "diode", "ideal"]},
                    "steepness": _num,
                    "comment": {"type": "string"},
                },
                "additionalProperties": False,
            },
        },
        "comment": {"type": "string"},
    },
    "additionalProperties": False,
}
SCHEMA = {
    "type": "object",
    "required": ["vessels", "inlets", "outlets"],
    "properties": {
        "format": {"const": FORMAT},
        "version": {"enum": list(VERSIONS)},
        "name": _name,
        "source": {"type": ["string", "object"]},
        "blood": {"type": "object",
                  "properties": {"rho": _pos, "mu": _nonneg},
                  "additionalProperties": False},
        "defaults": {"type": "object"},
        "coordinates": {"type": "object", "propertyNames": _name,
                        "additionalProperties": {"type": "array", "items": _num,
                                                 "minItems": 2, "maxItems": 3}},
        "initial": {"type": "object", "properties": {"p": _num, "q": _num},
                    "additionalProperties": False},
        "vessels": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["id", "from", "to", "length"],
                "properties": {
                    "id": _name,
                    "from": _node,
                    "to": _node,
                    "length": _pos,
                    "radius": _pos, "radius_distal": _pos,
                    "area": _pos, "area_distal": _pos,
                    "thickness": _pos, "thickness_distal": _pos,
                    "kind": {"enum": ["artery", "vein"]},
                    "m": _nonneg, "n": {"type": "number", "minimum": -2, "maximum": 0},
                    "wall": _wall_schema,
                    "stiffness": _stiffness_schema,
                    "p0": _num, "p_init": _num,
                    "gamma": {"type": "number", "exclusiveMinimum": -2},
                    "poisson": {"type": "number", "minimum": 0, "exclusiveMaximum": 1},
                    "ncells": {"type": "integer", "minimum": 1},
                    "dx": _pos,
                    "geometry": {
                        "type": "object", "required": ["points"],
                        "properties": {
                            "points": {"type": "array", "minItems": 2,
                                       "items": {"type": "array", "items": _num,
                                                 "minItems": 2, "maxItems": 3}},
                            "radius": {"type": "array", "items": _pos}},
                        "additionalProperties": False},
                    "comment": {"type": "string"},
                },
                "additionalProperties": False,
            },
        },
        "inlets": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["node", "period"],
                "properties": {
                    "node": _node,
                    "type": {"enum": ["flow", "pressure"]},
                    "period": _pos,
                    "waveform": _waveform_schema,
                    "comment": {"type": "string"},
                },
                "additionalProperties": False,
            },
        },
        "outlets": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["node", "type"],
                "properties": {
                    "node": _node,
                    "type": {"enum": ["rcr", "resistance", "reflection"]},
                    "R1": _pos, "R2": _pos, "C": _pos, "R": _pos,
                    "Rt": {"type": "number", "minimum": -1, "maximum": 1},
                    "p_out": _num,
                    "to": _name,
                    "comment": {"type": "string"},
                },
                "additionalProperties": False,
            },
        },
        "junctions": {
            "type": "array",
            "items": {
                "type": "object", "required": ["node"],
                "properties": {"node": _node,
                               "pressure": {"enum": ["total", "static"]},
                               "coupling": {"enum": ["riemann", "face"]}},
                "additionalProperties": False,
            },
        },
        "probes": {
            "type": "array",
            "items": {
                "type": "object", "required": ["vessel", "s"],
                "properties": {"name": _name, "vessel": _name,
                               "s": {"type": "number", "minimum": 0, "maximum": 1}},
                "additionalProperties": False,
            },
        },
        "lumped": _lumped_schema,
        "simulation": {
            "type": "object",
            "properties": {"cycles": {"type": "integer", "minimum": 1},
                           "sample_rate": _pos, "cfl": {"type": "number", "exclusiveMinimum": 0,
                                                        "maximum": 1},
                           "periodic_tol_mmHg": _pos, "dx": _pos,
                           "cells_per_wavelength": {"type": "number", "minimum": 1,
                                                    "maximum": 10000},
                           "plausibility_warnings": {"type": "boolean"},
                           "dt": _pos},
            "additionalProperties": False,
        },
    },
    "additionalProperties": False,
}


def schema_path(data, err) -> str:
    """'vessels[3] (aorta).length' for a jsonschema error."""
    return item_path(data, err.absolute_path)


def item_path(data, keys) -> str:
    """'vessels[3] (aorta).length' for the keys leading to an item of the description."""
    parts = []
    node = data
    for p in keys:
        if isinstance(p, int):
            label = f"[{p}]"
            try:
                item = node[p]
                if isinstance(item, dict) and ("id" in item or "node" in item):
                    name = item.get("id", item.get("node"))
                    if is_name(name):          # a bad name is shown once, as the value
                        label += f" ({name})"
            except (IndexError, KeyError, TypeError):
                pass
            parts.append(label)
        else:
            parts.append(("." if parts else "") + str(p))
        try:
            node = node[p]
        except (IndexError, KeyError, TypeError):
            node = None
    return "".join(parts) or "top level"


def non_finite(data, keys=()):
    """The keys of the first NaN or infinite number in the description (Python's json reads
    NaN and Infinity, which JSON itself does not have), or None."""
    if isinstance(data, float) and not math.isfinite(data):
        return list(keys)
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for k, v in items:
        found = non_finite(v, (*keys, k))
        if found is not None:
            return found
    return None


def _bad_key(obj) -> str:
    """The first key of an object that breaks the name rule."""
    return next((k for k in obj if not is_name(k)), "")


def schema_check(data, path):
    """NetworkError for the most specific schema violation (or a NaN / infinite number),
    naming the item and field."""
    import jsonschema
    if not isinstance(data, dict):
        raise NetworkError(f"{where(path)}a network file must hold a JSON object, got "
                           f"{type(data).__name__}")
    bad = non_finite(data)
    if bad is not None:
        value = data
        for k in bad:
            value = value[k]
        raise NetworkError(f"{where(path)}{item_path(data, bad)}: {value!r} is not a number "
                           f"(NaN and infinity are not allowed)")
    validator = jsonschema.Draft202012Validator(SCHEMA)
    errors = sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        # the most specific error first: deepest path
        err = max(errors, key=lambda e: len(e.absolute_path))
        at = schema_path(data, err)
        msg = err.message
        if err.validator == "required":
            msg = msg.replace("is a required property", "is missing (required)")
        elif err.validator == "additionalProperties":
            msg = "unknown field: " + msg.split("(")[-1].rstrip(")")
        elif err.validator == "pattern" or err.validator == "propertyNames":
            bad = err.instance if err.validator == "pattern" else _bad_key(err.instance)
            at = at if err.validator == "pattern" else f"{at} key"
            msg = f"{shown(bad)} is not a valid name ({NAME_RULE})"
        raise NetworkError(f"{where(path)}{at}: {msg}")

"""Warnings (not errors) for values that are valid but far from physiology: a radius or
a length off by a unit factor, a stiffness, resistance or compliance out of any vessel's
range, an inflow of litres per second into one vessel.  Each names the item, the field,
the value and the likely slip."""
from __future__ import annotations

import warnings

import numpy as np

from .errors import NetworkWarning

# (lowest, highest) plausible values, SI; far wider than physiology, so that a warning
# means a factor of 1000 somewhere
RADIUS = (2e-5, 0.05)           # m: 20 um .. 5 cm (the aortic root is ~1.5 cm)
LENGTH = (0.0, 2.0)             # m
MODULUS = (1e3, 1e9)            # Pa: veins ~1e4-1e5, arteries ~1e5-1e7
RESISTANCE = (1e5, 1e13)        # Pa s/m^3: terminal resistances ~1e7-1e11
COMPLIANCE = (1e-15, 1e-5)      # m^3/Pa: terminal compliances ~1e-12-1e-8
WAVE_SPEED = (0.05, 100.0)      # m/s: veins ~1, arteries ~3-15
MAX_INFLOW = 1e-3               # m^3/s (1 L/s) into one vessel; cardiac output is ~1e-4


def _off(value, lo_hi, what, unit, slip_low, slip_high):
    lo, hi = lo_hi
    if value > hi:
        return f"{what} = {value:g} {unit} is above {hi:g} {unit} ({slip_high}?)"
    if value < lo:
        return f"{what} = {value:g} {unit} is below {lo:g} {unit} ({slip_low}?)"
    return None


def implausible(vessels: list, data: dict, inflows: dict) -> list:
    """Messages for validated vessel entries, the outlets of `data` and the inlet
    waveforms {node: (t, flow [m^3/s])}."""
    out = []
    for v in vessels:
        pre = f"vessel {v['id']!r}"
        for key in ("radius", "radius_distal"):
            if key in v:
                out.append(_off(float(v[key]), RADIUS, f"{pre}: {key}", "m", "a radius in m typed in km",
                                "a radius in mm typed as m"))
        for key in ("area", "area_distal"):
            if key in v:
                r = float(np.sqrt(v[key] / np.pi))
                out.append(_off(r, RADIUS, f"{pre}: {key} (radius {r:.3g} m)", "m", "an area in m^2 typed "
                                "in larger units", "an area in mm^2 typed as m^2"))
        out.append(_off(float(v["length"]), LENGTH, f"{pre}: length", "m", "", "a length in cm or mm typed as m"))
        # with a stiffness given, the wall's moduli only set the ratio E0/Einf: any unit
        wall = {} if "stiffness" in v else (v.get("wall") or {})
        if "c0" in v.get("stiffness", {}):
            out.append(_off(float(v["stiffness"]["c0"]), WAVE_SPEED, f"{pre}: stiffness.c0", "m/s",
                            "a wave speed in m/s typed in larger units", "a wave speed in cm/s typed as m/s"))
        for key, val in wall.items():
            if key in ("E", "E0", "Einf") and val > 0:
                out.append(_off(float(val), MODULUS, f"{pre}: wall.{key}", "Pa", "a modulus in kPa or MPa typed "
                                "as Pa", "a modulus in Pa typed in larger units"))
    for k, o in enumerate(data.get("outlets", [])):
        pre = f"outlets[{k}] (node {o['node']!r})"
        for key in ("R1", "R2", "R"):
            if key in o and o[key] > 0:
                out.append(_off(float(o[key]), RESISTANCE, f"{pre}: {key}", "Pa s/m^3",
                                "a resistance in other units (mmHg s/mL is 1.33e8 Pa s/m^3)",
                                "a resistance in other units"))
        if "C" in o and o["C"] > 0:
            out.append(_off(float(o["C"]), COMPLIANCE, f"{pre}: C", "m^3/Pa",
                            "a compliance in other units (mL/mmHg is 7.5e-9 m^3/Pa)",
                            "a compliance in other units"))
    for node, (_t, q) in inflows.items():
        peak = float(np.max(np.abs(q))) if len(q) else 0.0
        if peak > MAX_INFLOW:
            out.append(f"inlet at node {node!r}: peak inflow {peak:g} m^3/s is over 1 L/s into one "
                       f"vessel (a flow in mL/s typed as m^3/s? give waveform.q_unit)")
    return [m for m in out if m]


def warn_implausible(vessels: list, data: dict, inflows: dict, where: str = "") -> list:
    """Issue a NetworkWarning for each implausible value; returns the messages."""
    msgs = implausible(vessels, data, inflows)
    for m in msgs:
        warnings.warn(f"{where}{m}", NetworkWarning, stacklevel=3)
    return msgs

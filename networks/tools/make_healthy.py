"""Write the calibrated healthy-adult variants of the bundled closed loops:
networks/adan56_closed_loop_healthy.json and networks/adan86_closed_loop_healthy.json.

Each is its source network with the parameters that `vesselnet calibrate NET --healthy`
found (vesselnet/run/calibrate_loop.py: factors on the source's values, the filling
pressure in mmHg), applied by the same `variant` function, at 75 beats per minute.  The
fits ran at dx = FIT_DX; the files run at dx = 1 cm (every vessel's cell count dropped in
favour of simulation.dx), where tests/test_calibrate_loop.py checks every band.  To fit
again: vesselnet calibrate adan56_closed_loop --healthy --dx 0.02 (adan86_closed_loop:
--dx 0.04), then copy the parameters of its report here.  Run from the
repository root:

    python networks/tools/make_healthy.py
"""
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from vesselnet.run.calibrate_loop import BANDS, HEART_RATE, scale_veins, variant  # noqa: E402

# source network: (fit mesh [m], runs of the fit, parameters found)
FITS = {
    "adan56_closed_loop": (0.02, 25, {
        "systole": 1.585549, "R_sys": 0.756613, "C_sys": 0.94835, "lv_EA": 0.846724,
        "lv_EB": 0.494798, "lv_V0": 0.668645, "rv_EA": 8.0, "ra_EB": 0.906647,
        "la_EB": 0.954429, "R_pul": 1.793445, "C_pul": 0.165477, "P_fill": 8.359886}),
    "adan86_closed_loop": (0.04, 55, {
        "systole": 2.048584, "R_sys": 0.891055, "C_sys": 1.537431, "lv_EA": 0.782349,
        "lv_EB": 1.025495, "lv_V0": 0.777002, "rv_EA": 2.923349, "ra_EB": 1.405628,
        "la_EB": 2.338471, "R_pul": 0.257351, "C_pul": 0.612893, "P_fill": 7.122300}),
}
RUN_DX = 0.01
# 1D veins widened by the fit (calibrate_loop.widen_veins: radius and thickness factors,
# so that no vein needs more than 12 mmHg at its distal end to carry its return)
VEINS_WIDENED = {
    "adan86_closed_loop": {
        "ulnar_vein_T7_R110": 1.9348, "radial_vein_T3_R120": 2.4322,
        "ulnar_vein_T7_L144": 1.9259, "radial_vein_T3_L154": 2.4522,
        "anterior_tibial_vein_T4_R50": 1.1047, "anterior_tibial_vein_T4_L80": 1.1046},
}


def healthy(name: str) -> dict:
    dx, runs, x = FITS[name]
    d0 = json.loads((ROOT / "networks" / f"{name}.json").read_text())
    widened = VEINS_WIDENED.get(name, {})
    d = variant(scale_veins(d0, widened), x)
    d["name"] = f"{name}_healthy"
    for v in d["vessels"]:
        v.pop("ncells", None)
        v.pop("dx", None)
    d.setdefault("simulation", {})["dx"] = RUN_DX
    d["source"]["calibration"] = {
        "tool": "vesselnet calibrate --healthy (vesselnet/run/calibrate_loop.py); written by "
                "networks/tools/make_healthy.py",
        "from": f"networks/{name}.json (the source parameters)",
        "heart_rate_per_min": HEART_RATE, "fit_dx_m": dx, "dx_m": RUN_DX, "runs": runs,
        "parameters": x, "veins_widened": widened,
        "parameters_meaning": "factors on the source network's values (systole: the "
                              "ventricles' contraction time; R_sys, C_sys: every bed's "
                              "resistances and compliance; lv_EA, lv_EB, lv_V0, rv_EA, ra_EB, "
                              "la_EB: the chambers; R_pul, C_pul: pulmonary resistances and "
                              "arterial compliances); P_fill: the pressure [mmHg] veins, "
                              "compartments and chambers start at (the arteries at 80 mmHg); "
                              "veins_widened: radius and wall-thickness factors of the 1D "
                              "veins whose distal pressure the fit found above 12 mmHg (the "
                              "reduced venous network's single forearm veins stand for the "
                              "paired deep and the superficial veins it leaves out)",
        "targets": {k: list(v) for k, v in BANDS.items()},
        "ranges": "docs/haemodynamics.md"}
    return d


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "networks" / "tools"))
    from common import write_network
    for name in FITS:
        write_network(healthy(name), f"{name}_healthy")
        print(f"wrote networks/{name}_healthy.json")

"""The 0D (lumped) layer: against the independent `circulation` package, conservation,
the activation law, and bad lumped input."""
import copy
import json

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.bundled import resolve_network
from vesselnet.model.lumped import activation
from vesselnet.network.errors import NetworkError


@pytest.fixture(scope="module")
def regazzoni():
    # a 1 ms step instead of the file's 0.25 ms (4x faster): what the test asserts holds at
    # either (stroke volume 69.78032 against 69.78046 mL, drift 1e-15 at both)
    net = vn.load_network("regazzoni2020")
    net.data.setdefault("simulation", {})["dt"] = 1e-3
    return vn.simulate(vn.Network.from_dict(net.data, path=net.path), cycles=10)


@pytest.mark.slow
def test_regazzoni_matches_circulation_package():
    """networks/regazzoni2020.json against circulation's Regazzoni2020 (same parameters)
    over the 10th beat (app/bench_closed.regazzoni, what 'vesselnet bench closed-loop'
    prints): every pressure and volume within 0.5% RMS of its range.  The package steps
    forward Euler; at its dt = 2e-5 s its own error is ~0.01% of the range."""
    pytest.importorskip("circulation.regazzoni2020")
    from vesselnet.app.bench_closed import regazzoni
    r = regazzoni()
    worst = {f"{q}_{name}": v for q in ("p", "V") for name, v in r[f"{q}_rms_rel"].items()}
    assert len(worst) == 12
    assert max(worst.values()) < 5e-3, worst
    # and far tighter than the bound in fact (0.08% at most today): a real check, not a loose one
    assert max(worst.values()) < 2e-3, worst


def test_regazzoni_conserves_blood_and_is_physiological(regazzoni):
    s = regazzoni.summary
    assert abs(s["blood_volume_drift"]) < 1e-12
    lv = s["heart"]["LV"]
    assert 60 < lv["SV_mL"] < 80 and 0.4 < lv["EF"] < 0.65 and 4 < lv["CO_L_min"] < 6.5
    # both ventricles eject the same volume per beat in a periodic state
    assert abs(s["heart"]["RV"]["SV_mL"] - lv["SV_mL"]) < 0.05
    _, V = regazzoni.lumped("LV", "V")
    _, Q = regazzoni.lumped("AV", "Q")
    dt = regazzoni.t[1] - regazzoni.t[0]
    # the aortic valve's flow over the beat is the stroke volume (within the sampling)
    assert abs(Q.sum() * dt * 1e6 - lv["SV_mL"]) < 0.02 * lv["SV_mL"]


def test_activation_is_blanco_feijoo():
    """e(t) against its closed form at chosen phases: rise, peak, relaxation, rest."""
    tC, TC, TR, T = 0.1, 0.25, 0.4, 0.8
    assert activation(tC, tC, TC, TR, T) == pytest.approx(0.0)
    assert activation(tC + TC / 2, tC, TC, TR, T) == pytest.approx(0.5)
    assert activation(tC + TC, tC, TC, TR, T) == pytest.approx(1.0)
    assert activation(tC + TC + TR / 3, tC, TC, TR, T) == pytest.approx(0.5 * (1 + np.cos(np.pi / 3)))
    assert activation(tC + TC + TR + 0.01, tC, TC, TR, T) == 0.0
    assert activation(tC + T + TC, tC, TC, TR, T) == pytest.approx(1.0)       # periodic


def _reg():
    return json.loads(resolve_network("regazzoni2020").read_text())


def _bad(mutate, match):
    d = _reg()
    mutate(d)
    with pytest.raises(NetworkError, match=match) as exc:
        vn.Network.from_dict(d).validate()
    assert "\n" not in str(exc.value)


def test_bad_lumped_input_named():
    L = lambda d: d["lumped"]
    _bad(lambda d: L(d)["compartments"][4].update(C=-1.0), r"compartments\[4\] \(AR_SYS\)\.C")
    _bad(lambda d: L(d)["compartments"][1].update(EB=0.0), r"\(LV\)\.EB")
    _bad(lambda d: L(d)["elements"][1].update(to="LV"), r"elements\[1\] \(AV\).*same")
    _bad(lambda d: L(d)["elements"][4].update(L=0), r"\(AR_SYS\)\.L: must be > 0")
    _bad(lambda d: L(d)["elements"][0].update(Rmax=0.001), r"\(MV\)\.Rmax: must exceed Rmin")
    # a compartment nobody connects
    _bad(lambda d: L(d)["compartments"].append({"id": "X", "type": "compliance", "C": 1.0, "p": 0}),
         r"\(X\): no element")
    # an open loop declared closed: drop the pulmonary venous return
    _bad(lambda d: L(d).update(elements=[e for e in L(d)["elements"] if e["id"] != "VEN_PUL"]),
         r"nothing flows (into|out of) it, but lumped.closed is true")
    _bad(lambda d: L(d)["elements"][2].update(to="nowhere"), r"'nowhere' is neither a compartment")


def test_version_1_files_load_unchanged():
    d = json.loads(resolve_network("boileau_b2_carotid").read_text())
    assert d.get("version", 1) == 1
    vn.Network.from_dict(copy.deepcopy(d)).validate()


def test_too_long_0d_step_is_refused_with_the_element_named():
    d = _reg()
    d["simulation"].update(dt=0.01, sample_rate=10.0)     # 10 ms steps (1 kHz would cap them)
    with pytest.raises(ValueError, match=r"too long for lumped element 'AV'.*give a dt below"):
        vn.simulate(vn.Network.from_dict(d), cycles=1)

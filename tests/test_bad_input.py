"""Bad input gives a clear ValueError naming the field and value; a blow-up is reported
with vessel, cell, position and time instead of NaNs."""
import numpy as np
import pytest

import vesselnet as vn
from vesselnet import backend, wall


def vessel(**kw):
    base = dict(length=0.2, ncells=20, A0=3e-4, wall=wall.sls(1e6, 8e5, 0.01), h0=1e-3, p0=0.0,
                name="aorta")
    base.update(kw)
    return vn.Vessel(**base)


@pytest.mark.parametrize("kw,msg", [
    (dict(A0=-1e-4), r"vessel 'aorta': A0 must be > 0 \[m\^2\], got A0 = -0.0001 at cell 0"),
    (dict(A0=np.r_[np.full(19, 3e-4), 0.0]), r"A0 must be > 0 .* at cell 19"),
    (dict(A=np.full(20, -2e-4)), r"A must be > 0"),
    (dict(h0=0.0), r"h0 must be > 0"),
    (dict(length=-1.0), r"length must be > 0"),
    (dict(ncells=0), r"ncells must be an integer >= 1"),
    (dict(rho=0.0), r"rho must be > 0"),
    (dict(m=-1.0, n=0.0), r"exponent m must be >= 0"),
    (dict(m=0.5, n=0.3), r"exponent n must lie in \[-2, 0\], got n = 0.3"),
    (dict(wall=vn.wall.WallLaw(-1e6, 5e5, 0.1)), r"E0 must be > 0, got E0 = -1000000.0"),
    (dict(wall=vn.wall.WallLaw(1e6, 2e6, 0.1)), r"Einf must not exceed E0"),
    (dict(wall=vn.wall.WallLaw(1e6, 5e5, -0.1)), r"tau_r must be >= 0, got tau_r = -0.1"),
    (dict(q=50.0), r"initial flow is supercritical at cell 0"),
    (dict(p=np.full(20, np.nan)), r"p must be finite"),
    (dict(bc="closed"), r"bc must be one of"),
    (dict(A0=np.ones(7) * 3e-4), r"A0 must be a scalar or have 20 values"),
])
def test_bad_vessel_parameters(kw, msg):
    with pytest.raises(ValueError, match=msg):
        vn.Solver(vessel(**kw))


@pytest.mark.parametrize("kw,msg", [(dict(cfl=1.5), "cfl"), (dict(nu=-1), "nu"),
                                    (dict(weno_eps=0), "weno_eps"), (dict(weno_eps=1e-40), "weno_eps"),
                                    (dict(weno="eno"), "weno"),
                                    (dict(mode="fast"), "mode"),
                                    (dict(mode="fused", workers=0), "workers"),
                                    (dict(mode="fused", workers=10 ** 6), "workers"),
                                    (dict(mode="serial", workers=2), "workers")])
def test_bad_solver_options(kw, msg):
    with pytest.raises(ValueError, match=msg):
        vn.Solver(vessel(), **kw)


@pytest.mark.parametrize("workers", [1, 2])
def test_blow_up_is_reported_with_vessel_cell_position_and_time(workers):
    # two strong streams collide in a very soft tube; the large time step (cfl = 1 with a
    # parabolic branch far beyond the CFL limit) makes the scheme unstable
    N = 40
    x = (np.arange(N) + 0.5) / N * 0.2
    v = vessel(ncells=N, q=np.where(x < 0.1, 1.0, -1.0) * 3e-4 * 1.5, wall=wall.elastic(2e5),
               name="soft")
    s = vn.Solver(v, cfl=1.0, nu=200.0, mode="fused",
                  workers=min(workers, backend.cpu_threads()))
    with pytest.raises(vn.SimulationError) as err:
        s.run(0.5)
    msg = str(err.value)
    assert "vessel 'soft'" in msg and "at cell" in msg and "x = " in msg and "t = " in msg
    # the values shown are those of the rejected state (here p became NaN), not the last good one
    assert "nan" in msg.lower()
    assert err.value.vessels == ["soft"] and err.value.t > 0


@pytest.mark.parametrize("network, length, match", [
    ("boileau_b3_thoracic_aorta", 1e-300, "too small or too large to compute"),
    ("circle_of_willis", 1e-300, "time steps per cycle"),
    ("circle_of_willis", 1e-9, "time steps per cycle")])
def test_a_vessel_too_short_to_run_is_refused_before_the_run(network, length, match):
    """A one-vessel network of 1e-300 m (scales that underflow: a network's vessels share
    the scales of its whole length), or a vessel of 1e-300 m or 1 nm among others (a time
    step that would take days per cycle) gets one line naming it, not a ZeroDivisionError
    or a hang."""
    import copy
    import json
    from pathlib import Path
    data = json.loads((Path(__file__).resolve().parents[1] / "networks"
                       / f"{network}.json").read_text())
    data = copy.deepcopy(data)
    data["vessels"][0]["length"] = length
    name = data["vessels"][0]["id"]
    with pytest.raises(ValueError, match=match) as err:
        vn.simulate(vn.Network.from_dict(data), cycles=1, dx=0.04, sample_rate=200)
    assert name in str(err.value) and "\n" not in str(err.value)


def test_the_step_limit_can_be_raised_or_lowered(monkeypatch):
    monkeypatch.setenv("VESSELNET_MAX_STEPS_PER_CYCLE", "100")
    with pytest.raises(ValueError, match="over the limit of 100"):
        vn.simulate("boileau_b4_aortic_bifurcation", cycles=1)


def test_a_node_that_fails_under_a_supersonic_inflow_says_how_fast_the_flow_was():
    """1 L/s into a 3 mm artery runs faster than its pressure waves (|u| / c = 4.3 in the
    inlet cell at the start of the failing step, from the wave speed of its own wall at
    that area, vesselnet.tubelaw): the inlet's Newton finds no star state, and the message
    gives that ratio and what it means, where before it named only the node and the time."""
    from vesselnet.model import tubelaw
    net = vn.Network("choke")
    net.add_vessel("a", "in", "j", length=0.1, radius=0.003, thickness=3e-4,
                   wall={"law": "elastic", "E": 4e5})
    for o in ("o1", "o2"):
        net.add_vessel(o, "j", o, length=0.1, radius=0.002, thickness=2e-4,
                       wall={"law": "elastic", "E": 4e5})
        net.add_outlet(o, "rcr", R1=1e8, R2=1e9, C=1e-10, p_out=0.0)
    net.add_inlet("in", period=1.0, t=[0, 0.1, 0.3, 1.0], q=[0, 1000, 0, 0], q_unit="mL/s")
    s = net.build_solver()
    with pytest.raises(vn.SimulationError) as err:
        s.run(1.0)
    msg = str(err.value)
    assert err.value.node == "in" and "did not converge" in msg
    assert "|u|/c in its end cells: a " in msg and "outruns its pressure waves" in msg
    shown = float(msg.split("|u|/c in its end cells: a ")[1].split()[0])
    # the ratio from the state the failing step started from, recomputed here
    from vesselnet.kernels import layout as L
    st = s._dev.cells_np(s._dev.st)[1 - int(s._dev.ints.to_numpy()[L.I_PAR])]
    v = s.vessels[0]
    A, q = st[0, v["offset"]], st[1, v["offset"]]
    c = tubelaw.wave_speed(A, v["A0"][0], v["K0"][0], v["m"], v["n"], v["rho"])
    assert shown == pytest.approx(abs(q / A) / c, abs=0.006) and shown > 1.0

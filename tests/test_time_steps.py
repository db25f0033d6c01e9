"""The time step of a network: which vessel sets it (issue 21's diagnosis), computed on the
host from the same rule the kernels apply every step."""
import vesselnet as vn


def _chain(short_length):
    """Two long vessels with a short one between them (a short vessel between two long)."""
    net = vn.Network("chain")
    for vid, a, b, length in (("long_a", "in", "j1", 0.2), ("short", "j1", "j2", short_length),
                              ("long_b", "j2", "out", 0.2)):
        net.add_vessel(vid, a, b, length=length, radius=0.01, thickness=1e-3,
                       wall={"law": "elastic", "E": 4e5}, dx=0.02)
    net.add_inlet("in", period=1.0, t=[0.0, 0.1, 0.3, 1.0], q=[0.0, 100.0, 0.0, 0.0],
                  q_unit="mL/s")
    net.add_outlet("out", "resistance", R=1e8)
    return net


def test_the_short_vessel_sets_the_time_step_and_the_kernels_agree():
    s = _chain(0.004).build_solver()
    own = s.vessel_time_steps()
    assert min(own, key=own.get) == "short"
    # its one 4 mm cell against 2 cm cells elsewhere: five times smaller a step
    assert 4.9 < own["long_a"] / own["short"] < 5.1
    # the kernels' own rule (kernels/timestep.py) gives the same first step
    assert abs(s.dt / min(own.values()) - 1) < 1e-12


def test_the_run_summary_names_the_vessel_and_the_steps_each_would_need():
    res = vn.simulate(_chain(0.004), cycles=1)
    ts = res.summary["time_step"]
    assert ts["limited_by"] == "short" and ts["limited_by_cells"] == 1
    own = ts["steps_per_cycle_own"]
    # the run takes about the short vessel's steps; the long ones would need a fifth
    assert abs(res.summary["steps_per_cycle"] / own["short"] - 1) < 0.05
    assert 4.5 < own["short"] / own["long_a"] < 5.5
    without = vn.simulate(_chain(0.02), cycles=1).summary
    assert own["short"] / without["steps_per_cycle"] > 4.5

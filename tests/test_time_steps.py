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


def test_the_cfl_number_from_the_command_line_scales_the_step_and_stays_on_resume(tmp_path,
                                                                                   capsys):
    """`vesselnet run --cfl C`: the step is C dx / (|u| + c), so 0.6 takes 1 / 0.6 times the
    steps of the default 1 (a network without a 0D part); the summary records it; a resumed
    run keeps it and refuses another."""
    import json

    from vesselnet.app.cli import main
    path = tmp_path / "chain.json"
    _chain(0.02).save(path)

    def run(out, *extra):
        assert main(["run", str(path), "--cycles", "1", "--quiet", "--single-rate", "--out",
                     str(tmp_path / out), *extra]) == 0
        return json.loads((tmp_path / out / "summary.json").read_text())

    default, slow = run("a"), run("b", "--cfl", "0.6", "--checkpoint-every", "1")
    assert default["cfl"] == 1.0 and slow["cfl"] == 0.6
    assert abs(slow["steps_per_cycle"] / default["steps_per_cycle"] - 1 / 0.6) < 0.03
    assert main(["run", "--resume", str(tmp_path / "b"), "--cycles", "2", "--quiet"]) == 0
    resumed = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert resumed["cfl"] == 0.6 and resumed["cycles"] == 2
    assert abs(resumed["steps"] / (2 * slow["steps"]) - 1) < 0.02
    capsys.readouterr()
    assert main(["run", "--resume", str(tmp_path / "b"), "--cycles", "3", "--cfl", "0.9"]) == 2
    assert "--cfl cannot change on --resume" in capsys.readouterr().err


def test_a_cfl_number_out_of_range_is_refused_in_one_line(tmp_path, capsys):
    from vesselnet.app.cli import main
    path = tmp_path / "chain.json"
    _chain(0.02).save(path)
    for bad in ("0", "-0.5", "1.5", "nan", "inf"):
        assert main(["run", str(path), "--cfl", bad, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--cfl must be in (0, 1]" in err[0] and bad in err[0]
    assert not (tmp_path / "o").exists()


def test_the_run_line_of_a_0d_network_names_no_cfl(tmp_path, capsys):
    """A network without vessels has no CFL number: `vesselnet run` says its step only."""
    from vesselnet.app.cli import main
    assert main(["run", "regazzoni2020", "--cycles", "1", "--quiet", "--out",
                 str(tmp_path / "r")]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    assert line.startswith("regazzoni2020: 1 cycles") and "(dt " in line and "CFL" not in line


def test_a_join_to_a_stiffer_vessel_shortens_the_softer_end_cells_step():
    """At a join the scheme's fluctuations integrate the system along the straight path
    between the two cells (K0 linear along it), so the soft end cell of a join to a
    100-fold stiffer vessel carries waves faster than its own: its step is its own CFL
    step over the mean path speed at the DOT's two Gauss points (numpy's Gauss-Legendre
    nodes here), the stiff cell's and the other cells' stay their own."""
    import numpy as np
    from vesselnet.solver.timestep import cell_speed_factors, join_speed_factors
    net = vn.Network("stent")
    for vid, a, b, E in (("soft_a", "in", "j1", 4e5), ("stiff", "j1", "j2", 4e7),
                         ("soft_b", "j2", "out", 4e5)):
        net.add_vessel(vid, a, b, length=0.1, radius=0.01, thickness=1e-3,
                       wall={"law": "elastic", "E": E}, dx=0.01)
    net.add_inlet("in", period=1.0, t=[0.0, 0.1, 0.3, 1.0], q=[0.0, 100.0, 0.0, 0.0],
                  q_unit="mL/s")
    net.add_outlet("out", "resistance", R=1e8)
    s = net.build_solver(multirate=False)
    assert s.joins == [(0, 1), (1, 2)]
    x, w = np.polynomial.legendre.leggauss(2)
    path = np.sum(w * np.sqrt(1.0 + 0.5 * (x + 1.0) * 99.0)) / np.sum(w)   # K0 from 1 to 100
    f = join_speed_factors(s.vessels, s.joins)
    assert abs(f[0, 1] / path - 1) < 1e-12 and abs(f[2, 0] / path - 1) < 1e-12
    assert 6.7 < path < 6.9
    assert list(f[1]) == [1.0, 1.0] and f[0, 0] == 1.0 and f[2, 1] == 1.0
    fac = cell_speed_factors(s.vessels, s.joins)
    assert list(fac[0][:-1]) == [1.0] * 9 and fac[0][-1] == f[0, 1]
    own = s.vessel_time_steps()
    # the soft vessel's end cell now sets its step: its cells' own step over the factor
    alone = vn.Network.from_dict(dict(net.data, vessels=net.data["vessels"][:1],
                                      outlets=[{"node": "j1", "type": "resistance",
                                                "R": 1e8}])).build_solver()
    assert abs(own["soft_a"] * path / alone.vessel_time_steps()["soft_a"] - 1) < 1e-12
    # and the kernels' first step is the smallest of them, as before
    assert abs(s.dt / min(own.values()) - 1) < 1e-12


def test_the_stented_aorta_runs_on_the_pulse_meshes_that_blew_up():
    """thoracic_aorta_stented (a stent 100 times stiffer than the aorta, joined to it) on
    the pulse mesh at 80 and 100 cells per wavelength, where the stent has two cells and
    stays joined: with the aorta's end cells at the stent stepping by their own wave speed
    the run blew up within 0.08 s (A < 0 in 'proximal' next to the stent; at 35-55 cells
    per wavelength too, where the one-cell stent is now coupled by junctions,
    topology.split_wall_jumps); with the path's speed in their step it runs its beat with
    pressures between those of the inflow and the outlet."""
    import numpy as np
    for N in (80.0, 100.0):
        s = vn.load_network("thoracic_aorta_stented").pulse_meshed(N).build_solver()
        assert len(s.joins) == 2, N
        res = vn.simulate("thoracic_aorta_stented", cycles=1, cells_per_wavelength=N)
        P = res.values("P") / 133.322
        assert np.all(np.isfinite(P)) and -1.0 < P.min() and P.max() < 80.0, (N, P.min(), P.max())


def test_the_default_cfl_is_one_without_a_0d_part_and_the_papers_with_one():
    """A run that names no CFL number takes 1 on an open network (10% fewer steps than 0.9
    for the same errors: docs/numerics.md), 0.9 where a heart or other 0D part is coupled,
    and the file's simulation.cfl where it has one; the first step follows it."""
    from pathlib import Path
    from vesselnet.solver.timestep import CFL_LUMPED, CFL_OPEN
    nets = Path(__file__).resolve().parents[1] / "networks"
    open_ = _chain(0.02).build_solver()
    paper = _chain(0.02).build_solver(cfl=0.9)
    assert CFL_OPEN == open_.cfl == 1.0 and CFL_LUMPED == 0.9
    assert abs(open_.dt / paper.dt - 1 / 0.9) < 1e-12
    closed = vn.load_network(nets / "regazzoni2020.json")
    assert closed.validate()._validated.get("lumped")
    loop = vn.load_network(nets / "adan56_closed_loop.json").build_solver(dx=0.2)
    assert loop.nlump > 0 and loop.cfl == 0.9
    assert vn.load_network(nets / "thoracic_aorta_healthy.json").build_solver().cfl == 0.9


def test_a_checkpoint_that_records_no_cfl_resumes_at_the_default_it_ran_at(tmp_path):
    """Checkpoints made before open networks took CFL 1 record the number only where it was
    given: one that records none ran at 0.9 and resumes at 0.9, with the steps of a run at
    0.9 throughout (not 1's)."""
    import json

    from vesselnet.app.cli import main
    from vesselnet.run.checkpoint import read_checkpoint, write_checkpoint
    path = tmp_path / "chain.json"
    _chain(0.02).save(path)

    def run(out, *extra):
        assert main(["run", str(path), "--quiet", "--single-rate", "--out", str(tmp_path / out),
                     *extra]) == 0
        return json.loads((tmp_path / out / "summary.json").read_text())

    ref = run("ref", "--cycles", "2", "--cfl", "0.9")
    run("old", "--cycles", "1", "--cfl", "0.9", "--checkpoint-every", "1")
    ck_path = next((tmp_path / "old").rglob("checkpoint*.npz"))
    ck = read_checkpoint(ck_path)
    assert ck["meta"]["options"]["cfl"] == 0.9
    ck["meta"]["options"]["cfl"] = None                      # as made before 2026-12-18
    meta = {k: v for k, v in ck["meta"].items() if k not in ("format", "version")}
    write_checkpoint(ck_path, ck["state"], ck["prev"], meta)
    assert main(["run", "--resume", str(tmp_path / "old"), "--cycles", "2", "--quiet"]) == 0
    resumed = json.loads((tmp_path / "old" / "summary.json").read_text())
    # CFL 1 would take 10% fewer steps
    assert resumed["cfl"] == 0.9 and abs(resumed["steps"] / ref["steps"] - 1) < 0.01

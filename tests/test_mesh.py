"""The pulse mesh (vesselnet/network/mesh.py): the harmonics of the inflow, each vessel's cells
from its own wave speed, which mesh wins where several are given, and the command line."""
import json

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.network import mesh
from vesselnet.network.errors import NetworkError, NetworkWarning

RHO = 1060.0


def _harmonic_wave(period, amps, n=400):
    """Samples of q(t) = 1e-5 (1 + sum_k a_k sin(2 pi k t / T)) over one period."""
    t = np.arange(n) * (period / n)
    v = 1e-5 * (1.0 + sum(a * np.sin(2 * np.pi * (k + 1) * t / period) for k, a in enumerate(amps)))
    return t, v


@pytest.mark.parametrize("k", [1, 3, 7])
def test_a_pure_harmonic_needs_exactly_that_harmonic(k):
    amps = [0.0] * (k - 1) + [0.3]
    assert mesh.pulse_harmonics([_harmonic_wave(0.8, amps)], 0.8) == k


def test_the_harmonics_hold_the_energy_fraction():
    # energies 1, 1/4, 1/16, ... (amplitudes 1, 1/2, 1/4, ...): the smallest H whose
    # cumulative energy reaches ENERGY of the total, computed from the geometric series
    amps = [0.5 ** j for j in range(12)]
    E = np.cumsum([a * a for a in amps])
    expect = int(np.searchsorted(E / E[-1], mesh.ENERGY)) + 1
    assert mesh.pulse_harmonics([_harmonic_wave(1.0, [0.1 * a for a in amps], n=2000)], 1.0) == expect
    # several inlets: the one that needs most decides
    assert mesh.pulse_harmonics([_harmonic_wave(1.0, [0.2]), _harmonic_wave(1.0, [0, 0, 0, 0.1])],
                                1.0) == 4


def test_no_inlet_takes_the_default_and_a_constant_one_harmonic():
    assert mesh.pulse_harmonics([], 1.0) == mesh.H_DEFAULT
    assert mesh.pulse_harmonics([(np.array([0.0, 0.5]), np.array([2e-5, 2e-5]))], 1.0) == 1


def _network(K=(4e4, 1.6e5), lengths=(0.3, 0.3), simulation=None, **vessel_mesh):
    """Two elastic arteries in series with direct stiffnesses K [Pa] (c^2 = K / (2 rho)), a
    3-harmonic inflow."""
    net = vn.Network("two", rho=RHO)
    net.add_vessel("a", "in", "j", length=lengths[0], radius=0.01, stiffness={"K": K[0]},
                   wall={"law": "elastic", "E": 1.0}, **vessel_mesh.get("a", {}))
    net.add_vessel("b", "j", "out", length=lengths[1], radius=0.008, stiffness={"K": K[1]},
                   wall={"law": "elastic", "E": 1.0}, **vessel_mesh.get("b", {}))
    t, q = _harmonic_wave(0.9, [0.5, 0.2, 0.1])
    net.add_inlet("in", period=0.9, t=list(t), q=list(q))
    net.add_outlet("out", "rcr", R1=1e7, R2=1e8, C=1e-9)
    if simulation:
        net.data["simulation"] = simulation
    return net


def _cells(net):
    return {v["id"]: v["ncells"] for v in net.validate()._validated["vessels"]}


def _expected(net, N):
    """ceil(L H N / (c T)) from the tube law c = sqrt(K / (2 rho)) of the arterial law."""
    val = net.validate()._validated
    H = val["mesh"]["harmonics"]
    out = {}
    for v in val["vessels"]:
        c = np.sqrt(v["stiffness"]["K"] / (2 * RHO))
        out[v["id"]] = int(np.ceil(v["length"] * H * N / (c * 0.9)))
    return out


def test_a_vessel_without_a_mesh_gets_cells_from_its_own_wave_speed():
    net = _network()
    val = net.validate()._validated
    H = mesh.pulse_harmonics([_harmonic_wave(0.9, [0.5, 0.2, 0.1])], 0.9)
    assert val["mesh"] == mesh.describe(H, mesh.CELLS_PER_WAVELENGTH, 0.9)
    cells = _cells(net)
    assert cells == _expected(net, mesh.CELLS_PER_WAVELENGTH)
    # four times the stiffness: twice the wave speed, half the cells (same length)
    assert cells["a"] == pytest.approx(2 * cells["b"], abs=1)


def _series(lengths, K):
    """Arteries in series (lengths [m], direct stiffnesses [Pa]) from a 3-harmonic inflow."""
    net = vn.Network("series", rho=RHO)
    for k, (length, stiff) in enumerate(zip(lengths, K)):
        net.add_vessel(f"v{k}", f"n{k}", f"n{k + 1}", length=length, radius=0.01,
                       stiffness={"K": stiff}, wall={"law": "elastic", "E": 1.0})
    t, q = _harmonic_wave(0.9, [0.5, 0.2, 0.1])
    net.add_inlet("n0", period=0.9, t=list(t), q=list(q))
    net.add_outlet(f"n{len(lengths)}", "rcr", R1=1e7, R2=1e8, C=1e-9)
    return net


def _transit(net):
    """Each vessel's cell transit time at rest, dx / c [s] (c^2 = K / (2 rho))."""
    return {v["id"]: v["length"] / v["ncells"] / np.sqrt(v["stiffness"]["K"] / (2 * RHO))
            for v in net.validate()._validated["vessels"]}


def test_one_cell_vessels_get_two_cells_where_no_cell_gets_quicker_than_the_quickest(monkeypatch):
    """Every vessel here has one lumen (all are the trunk).  At 30 cells per wavelength of
    the third harmonic a cell is 4.3 cm long here (c = 4.3 m/s), so a 1 cm and a 3 mm
    vessel have one cell each by ceil(L / dx): the 1 cm vessel's
    halves (5 mm) are still crossed more slowly than the 3 mm cell, so it gets two; the 3 mm
    one keeps its one, and the quickest transit (the network's shortest step) stays that of
    the rule without two cells; twice the wave speed in the 1 cm vessel makes its halves
    quicker than the 3 mm cell, and it keeps one cell too."""
    net = _series((0.3, 0.01, 0.003), (4e4, 4e4, 4e4))
    assert _cells(net) == {"v0": 7, "v1": 2, "v2": 1}
    with_two = min(_transit(net).values())
    monkeypatch.setattr(mesh, "MIN_CELLS", 1)
    net = _series((0.3, 0.01, 0.003), (4e4, 4e4, 4e4))
    assert _cells(net) == {"v0": 7, "v1": 1, "v2": 1}
    assert min(_transit(net).values()) == with_two
    monkeypatch.undo()
    assert _cells(_series((0.3, 0.01, 0.003), (4e4, 1.6e5, 4e4))) == {"v0": 7, "v1": 1, "v2": 1}
    a = [3e-4] * 3
    assert mesh.two_cells_where_free([0.3, 0.01, 0.003], [4.3] * 3, a, [7, 1, 1]) == [7, 2, 1]
    assert mesh.two_cells_where_free([0.3, 0.01], [4.3] * 2, a[:2], [7, 1]) == [7, 1]  # the quickest
    # a side branch of less than TRUNK_AREA of the largest lumen keeps its one cell
    narrow = 0.99 * mesh.TRUNK_AREA * 3e-4
    assert mesh.two_cells_where_free([0.3, 0.01, 0.003], [4.3] * 3, [3e-4, narrow, 3e-4],
                                     [7, 1, 1]) == [7, 1, 1]


def test_cells_per_wavelength_scales_every_vessel():
    net = _network(simulation={"cells_per_wavelength": 60})
    assert net.validate()._validated["mesh"]["cells_per_wavelength"] == 60
    assert _cells(net) == _expected(net, 60)


def test_own_meshes_win_over_the_pulse_rule():
    net = _network(a={"ncells": 7}, b={"dx": 0.1})
    assert _cells(net) == {"a": 7, "b": 3}
    assert net.validate()._validated["mesh"] is None          # no vessel uses the rule
    net = _network(simulation={"dx": 0.05}, a={"ncells": 7})
    assert _cells(net) == {"a": 7, "b": 6}
    net = _network(a={"ncells": 7})                             # b alone by the rule
    assert _cells(net)["a"] == 7 and _cells(net)["b"] == _expected(net, mesh.CELLS_PER_WAVELENGTH)["b"]
    # pulse_meshed sets the file's meshes aside
    pm = _network(simulation={"dx": 0.05}, a={"ncells": 7}).pulse_meshed(40)
    assert _cells(pm) == _expected(pm, 40)


def test_a_tiny_cell_transit_is_refused_by_the_cell_limit():
    with pytest.raises(NetworkError, match="cells"):
        _network(simulation={"cells_per_wavelength": 10000, "plausibility_warnings": False},
                 lengths=(1e6, 0.3)).validate()


@pytest.mark.parametrize("value", [0, 0.5, -3, 1e9, "many"])
def test_bad_cells_per_wavelength_is_refused_naming_the_field(value):
    with pytest.raises(NetworkError, match="cells_per_wavelength"):
        _network(simulation={"cells_per_wavelength": value}).validate()


def test_simulate_reports_the_mesh_and_refuses_two_meshes():
    net = _network()
    res = vn.simulate(net, cycles=1, cells_per_wavelength=30)
    rep = res.summary["mesh"]
    assert rep["rule"] == "pulse" and rep["cells_per_wavelength"] == 30
    assert res.summary["cells"] == sum(_expected(net.pulse_meshed(30), 30).values())
    assert vn.simulate(net, cycles=1, dx=0.05).summary["mesh"] == {"rule": "dx", "dx_m": 0.05}
    with pytest.raises(ValueError, match="not both"):
        vn.simulate(net, cycles=1, dx=0.05, cells_per_wavelength=30)


def test_cli_check_and_run_with_cells_per_wavelength(tmp_path, capsys):
    from vesselnet.app.cli import main
    f = tmp_path / "two.json"
    f.write_text(json.dumps(_network().data))
    assert main(["check", str(f), "--cells-per-wavelength", "40"]) == 0
    out = capsys.readouterr().out
    assert "pulse rule: 40 cells per wavelength" in out
    assert main(["run", str(f), "--cells-per-wavelength", "40", "--cycles", "1", "--quiet",
                 "--out", str(tmp_path / "r")]) == 0
    assert "cells (40 per wavelength of harmonic" in capsys.readouterr().out
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["mesh"]["cells_per_wavelength"] == 40
    assert main(["run", str(f), "--cells-per-wavelength", "40", "--dx", "0.01", "--quiet",
                 "--out", str(tmp_path / "r2")]) != 0
    assert "not both" in capsys.readouterr().err
    assert not (tmp_path / "r2").exists()


def test_a_noisy_inflow_is_meshed_finely_with_a_warning():
    net = _network()
    rng = np.random.default_rng(1)
    t = np.arange(2000) * (0.9 / 2000)
    net.data["inlets"][0]["waveform"] = {"t": list(t), "q": list(1e-5 * (1 + 0.3 * rng.standard_normal(2000)))}
    with pytest.warns(NetworkWarning, match="harmonics"):
        val = net.validate()._validated
    assert val["mesh"]["harmonics"] > mesh.HARMONICS_WARN
    assert _cells(net) == _expected(net, mesh.CELLS_PER_WAVELENGTH)


def test_the_pulse_mesh_errs_less_than_one_dx_at_equal_cells():
    """A compliant vessel (c = 4 m/s) feeding a stiff one (c = 8 m/s), 3 cycles: at the same
    total cells the pulse mesh gives the compliant vessel twice the stiff one's cells (the
    same cells per wavelength), and the pressure errs less, at the worst and at the median
    recorded point, than with one dx everywhere (both against a run 8 times finer).
    Measured: 4.1 / 1.9% against 4.9 / 2.3%."""
    def run(net):
        res = vn.simulate(net, cycles=3, multirate=False)
        return res.values("P"), res.summary["cells"]

    def err(P, ref):
        e = np.sqrt(np.mean((P - ref) ** 2, axis=1)) / np.ptp(ref, axis=1)
        return np.array([np.max(e), np.median(e)])
    K = (2 * RHO * 4.0 ** 2, 2 * RHO * 8.0 ** 2)          # c = 4 and 8 m/s at rest
    pulse = _network(K=K, lengths=(0.6, 0.6)).pulse_meshed(32)
    P_pulse, n = run(pulse)
    assert _cells(pulse) == {"a": 16, "b": 8}
    P_dx, n_dx = run(_network(K=K, lengths=(0.6, 0.6), simulation={"dx": 1.2 / n}))
    assert n_dx == n
    ref, _ = run(_network(K=K, lengths=(0.6, 0.6)).pulse_meshed(256))
    e_pulse, e_dx = err(P_pulse, ref), err(P_dx, ref)
    assert np.all(e_pulse < 0.9 * e_dx), (e_pulse, e_dx)


def test_a_cohort_keeps_the_nominal_pulse_mesh():
    """Variants that change the wave speed (stiffness, radius) or the length keep the
    nominal network's pulse mesh, so the members share one mesh (lanes pack them); a vessel
    meshed by a dx keeps ceil(length / dx)."""
    from vesselnet.run.variants import scaled
    net = _network(b={"dx": 0.05})
    base = _cells(net)
    for var in ({"stiffness": 4.0}, {"radius": 0.5}, {"length": 2.0}):
        cells = _cells(scaled(net, var))
        assert cells["a"] == base["a"], var
        assert cells["b"] == (12 if "length" in var else 6), var
    # the same scalings on the network itself (not a cohort) move the pulse mesh
    d = json.loads(json.dumps(net.data))
    d["vessels"][0]["stiffness"]["K"] *= 4.0
    assert _cells(vn.Network.from_dict(d))["a"] == pytest.approx(base["a"] / 2, abs=1)

"""The reconstruction scales: one set of characteristic values per connected network (the
paper's appendix A.1 with its one domain read as the whole 1D network), computed here from
the vessels' own lengths and areas, not from the solver's code."""
import numpy as np

import vesselnet as vn
from vesselnet.solver.layout import RHO_BAR, T_BAR


def _expected(vessels):
    """(A, q, p) scales of the paper's appendix for one domain: A the mean of A(x, 0) over
    its length, U = L / Tbar, q by A U, p by rho_bar U^2."""
    length = sum(v["length"] for v in vessels)
    area = sum(np.mean(v["A"]) * v["length"] for v in vessels) / length
    U = length / T_BAR
    return np.array([area, area * U, RHO_BAR * U * U])


def test_every_vessel_of_a_network_shares_the_scales_of_its_whole_length():
    sol = vn.load_network("adan56").pulse_meshed(21).build_solver()
    want = _expected(sol.vessels)
    assert len(sol.vessels) == 77 and want[0] > 0
    for v in sol.vessels:
        np.testing.assert_allclose(v["scales"], want, rtol=1e-12)


def test_one_vessel_keeps_the_papers_scales_of_its_own_length():
    sol = vn.load_network("boileau_b3_thoracic_aorta").build_solver()
    (v,) = sol.vessels
    np.testing.assert_allclose(v["scales"], [np.mean(v["A"]), np.mean(v["A"]) * v["length"],
                                             RHO_BAR * v["length"] ** 2], rtol=1e-12)


def test_multirate_splitting_joins_keeps_the_scales():
    """Multirate makes joins between vessels of different rates junctions: the network and
    so its scales stay the same as single rate's."""
    net = vn.load_network("adan56").pulse_meshed(21)
    single = net.build_solver()
    multi = net.build_solver(multirate=True)
    assert len(multi.nodes) > len(single.nodes)          # some joins became junctions
    for a, b in zip(single.vessels, multi.vessels):
        assert a["name"] == b["name"] and a["scales"] == b["scales"]


def test_members_of_an_ensemble_keep_the_scales_of_their_own_network():
    """Two networks side by side in one solver (an ensemble's batch) are two domains: each
    vessel has the scales its network has alone."""
    from vesselnet.run.ensemble import stack
    a = vn.load_network("boileau_b4_aortic_bifurcation")
    b = vn.load_network("circle_of_willis")
    vessels, joins, nodes, _offsets = stack([a.build_parts(prefix="a/"), b.build_parts(prefix="b/")])
    both = vn.Solver(vessels, joins=joins, nodes=nodes)
    alone = [x for net in (a, b) for x in net.build_solver().vessels]
    assert len(alone) == len(both.vessels)
    for x, y in zip(alone, both.vessels):
        assert x["scales"] == y["scales"]
    assert both.vessels[0]["scales"] != both.vessels[-1]["scales"]


def test_unusable_scales_name_the_vessel_with_the_most_extreme_size():
    """Scales that underflow or overflow are refused in one line naming the vessel whose
    length or lumen is furthest from 1 (m, m^2), not the network's first vessel."""
    import pytest
    from vesselnet.solver.layout import _check_scales
    members = [{"name": "ok", "length": 0.1, "A0": np.array([3e-4])},
               {"name": "tiny", "length": 1e-300, "A0": np.array([3e-4])}]
    with pytest.raises(ValueError, match=r"vessel 'tiny'.*network of 2 vessels") as err:
        _check_scales(members, (3e-4, 0.0, 0.0))
    assert "\n" not in str(err.value)
    _check_scales(members, (3e-4, 3e-5, 10.0))            # usable scales pass

"""ParaView export: the .vtp files read back with VTK hold the run's own numbers."""

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.app.cli import main

vtk = pytest.importorskip("vtk", reason='ParaView export needs the optional extra: pip install "vesselnet[vtk]"')
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402


def _read(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


@pytest.mark.parametrize("snapshots", [False, True])
def test_vtp_frames_hold_the_pressures_of_results_npz(tmp_path, snapshots):
    out = tmp_path / "r"
    args = ["run", "boileau_b4_aortic_bifurcation", "--cycles", "2", "--dx", "0.01", "--quiet",
            "--out", str(out)]
    assert main(args + (["--snapshots"] if snapshots else [])) == 0
    assert main(["export", str(out), "--vtk", "--every", "100"]) == 0
    res = vn.Results.load(out)
    frames = sorted((out / "vtk").glob("frame_*.vtp"))
    assert len(frames) == len(range(0, len(res.t), 100))
    pvd = (out / "vtk" / "results.pvd").read_text()
    assert pvd.count("<DataSet") == len(frames)
    with np.load(out / "results.npz") as z:
        P_npz, vessel, s = z["P"], z["vessel"], z["s"]
    for frame in (frames[0], frames[-1]):
        k = int(frame.stem.split("_")[1])
        poly = _read(frame)
        assert poly.GetNumberOfLines() == len(res.network["vessels"])
        P = vtk_to_numpy(poly.GetPointData().GetArray("P"))
        pts = vtk_to_numpy(poly.GetPoints().GetData())
        first = 0
        for v in res.network["vessels"]:
            line = poly.GetCell(res.network["vessels"].index(v))
            n = line.GetNumberOfPoints()
            got = P[first:first + n]
            if snapshots:            # every cell, as in snapshots.npz
                np.testing.assert_array_equal(got, res.snapshots[v["id"]]["p"][k])
            else:                    # the recorded points of the vessel, inlet to outlet
                sel = np.flatnonzero(vessel == v["id"])
                order = sel[np.argsort(s[sel], kind="stable")]
                _, keep = np.unique(s[order], return_index=True)
                np.testing.assert_array_equal(got, P_npz[order[keep], k])
            assert np.all(pts[first:first + n, 2] == 0.0)
            first += n
        assert first == len(P)


def test_export_without_a_format_is_a_clear_error(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "boileau_b2_carotid", "--cycles", "1", "--quiet", "--out", str(out)]) == 0
    assert main(["export", str(out)]) == 2
    assert "--vtk" in capsys.readouterr().err


def test_vtp_follows_the_networks_own_coordinates(tmp_path):
    import json
    from vesselnet import bundled
    d = json.loads((bundled.networks_dir() / "boileau_b4_aortic_bifurcation.json").read_text())
    nodes = list(dict.fromkeys(n for v in d["vessels"] for n in (v["from"], v["to"])))
    d["coordinates"] = {n: [0.01 * k, -0.1 * k, 0.02 * k * k] for k, n in enumerate(nodes)}
    f = tmp_path / "b4xyz.json"
    f.write_text(json.dumps(d))
    out = tmp_path / "r"
    assert main(["run", str(f), "--cycles", "1", "--dx", "0.01", "--quiet", "--out", str(out)]) == 0
    assert main(["export", str(out), "--vtk", "--every", "10000"]) == 0
    poly = _read(sorted((out / "vtk").glob("frame_*.vtp"))[0])
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    res = vn.Results.load(out)
    first = 0
    for v in d["vessels"]:
        n = poly.GetCell(d["vessels"].index(v)).GetNumberOfPoints()
        a, b = np.array(d["coordinates"][v["from"]]), np.array(d["coordinates"][v["to"]])
        s = sorted({ss for vv, ss, _ in res.labels if vv == v["id"]})
        np.testing.assert_allclose(pts[first:first + n], a + np.array(s)[:, None] * (b - a), atol=1e-15)
        first += n
    d["coordinates"].pop(nodes[0])
    f.write_text(json.dumps(d))
    with pytest.raises(vn.NetworkError, match=f"coordinates: node '{nodes[0]}' has none"):
        vn.load_network(f)

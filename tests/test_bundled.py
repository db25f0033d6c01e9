"""Bundled networks by name, wherever the process runs."""
import os

import pytest

import vesselnet as vn
from vesselnet import bundled


def test_every_bundled_network_loads_by_name_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "adan56").mkdir()            # a results folder of that name does not shadow it
    names = bundled.network_names()
    assert {"adan56", "boileau_b2_carotid", "circle_of_willis", "pwdb116"} <= set(names)
    for name in names:
        net = vn.load_network(name)
        assert net.path.parent == bundled.networks_dir() and (net.vessel_ids or "lumped" in net.data)
    assert vn.load_network("adan56.json").name == "adan56"


def test_an_unknown_name_says_no_such_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(vn.NetworkError, match="adan57: no such file"):
        vn.load_network("adan57")


def test_a_local_file_wins_over_a_bundled_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    src = (bundled.networks_dir() / "boileau_b2_carotid.json").read_text()
    (tmp_path / "adan56.json").write_text(src)
    assert vn.load_network("adan56.json").name == "boileau_b2_carotid"
    assert os.path.samefile(vn.load_network("adan56.json").path, tmp_path / "adan56.json")

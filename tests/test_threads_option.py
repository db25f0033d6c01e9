"""Thread count options: checked before Taichi starts, with a clear error."""
import pytest

from vesselnet import backend
from vesselnet.app.cli import main


@pytest.mark.parametrize("value", ["0", "-2", "two"])
def test_bad_thread_count_is_rejected(monkeypatch, value):
    monkeypatch.setenv("VESSELNET_THREADS", value)
    with pytest.raises(ValueError, match=f"VESSELNET_THREADS.*got '{value}'"):
        backend.init()


def test_cli_rejects_bad_threads(capsys):
    rc = main(["--threads", "0", "info"])
    assert rc == 2 and "threads" in capsys.readouterr().err


def test_usable_cpus_honours_affinity_and_cgroup_quota(tmp_path, monkeypatch):
    monkeypatch.setattr(backend.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3, 4})
    quota = tmp_path / "cpu.max"
    quota.write_text("250000 100000\n")          # 2.5 CPUs -> 3
    assert backend.usable_cpus(str(quota)) == 3
    quota.write_text("max 100000\n")
    assert backend.usable_cpus(str(quota)) == 5
    assert backend.usable_cpus(str(tmp_path / "absent")) == 5

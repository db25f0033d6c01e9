"""Thread count options: checked before Taichi starts, with a clear error."""
import pytest

from vesselnet import backend
from vesselnet.cli import main


@pytest.mark.parametrize("value", ["0", "-2", "two"])
def test_bad_thread_count_is_rejected(monkeypatch, value):
    monkeypatch.setenv("VESSELNET_THREADS", value)
    with pytest.raises(ValueError, match=f"VESSELNET_THREADS.*got '{value}'"):
        backend.init()


def test_cli_rejects_bad_threads(capsys):
    rc = main(["--threads", "0", "info"])
    assert rc == 2 and "threads" in capsys.readouterr().err

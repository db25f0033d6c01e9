"""The console script's subcommands and exit codes."""
import json

from vesselnet.app import cli


def test_riemann_json(capsys):
    assert cli.main(["riemann", "RP4", "--ncells", "50", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["problem"] == "RP4" and out["steps"] > 0
    assert 0 < out["L1"]["A"] < 0.05


def test_bad_problem_exits_2_with_one_line(capsys):
    assert cli.main(["riemann", "RP9"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("vesselnet: error: unknown Riemann problem 'RP9'") and "\n" not in err


def test_info(capsys):
    assert cli.main(["info"]) == 0
    assert "vesselnet" in capsys.readouterr().out


def test_json_output_is_one_json_object_on_stdout():
    """--json: stdout holds exactly one JSON object (no Taichi banner)."""
    import json as _json
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "vesselnet", "riemann", "RP1", "--ncells", "40",
                        "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = _json.loads(r.stdout)
    assert out["problem"] == "RP1" and out["max_abs_u"] < 1e-10

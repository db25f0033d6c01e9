"""The results page in a real headless browser (Debian's chromium): it draws one element
per vessel, the slider changes what is drawn, and clicking a vessel shows its waveforms."""
import json
import re
import shutil
import subprocess

import pytest

import vesselnet as vn
from vesselnet.app.cli import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _browser(url, *extra):
    return subprocess.run([CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
                           "--virtual-time-budget=5000", *extra, url], capture_output=True,
                          text=True, timeout=120)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("page") / "r"
    assert main(["run", "boileau_b4_aortic_bifurcation", "--cycles", "2", "--snapshots", "--quiet",
                 "--out", str(out)]) == 0
    assert main(["view", str(out)]) == 0
    return out


def test_page_is_self_contained(page):
    html = (page / "index.html").read_text()
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=|https?://(?!www\.w3\.org/2000/svg)", html)
    assert len(html) < 3_000_000


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium (Debian package 'chromium'; .ci/run "
                                             "installs it where it can)")
def test_page_draws_animates_and_shows_a_clicked_vessel(page, tmp_path):
    url = (page / "index.html").as_uri() + "#selftest"
    r = _browser(url, "--dump-dom")
    m = re.search(r'<pre id="selftest">([^<]*)</pre>', r.stdout)
    assert m and m.group(1), r.stderr[-2000:]
    got = json.loads(m.group(1))
    res = vn.Results.load(page)
    vessels = [v["id"] for v in res.network["vessels"]]
    assert got["vessels"] == len(vessels)
    assert got["lines"] >= sum(len(res.snapshots[v]["x"]) for v in vessels)   # a line per cell
    assert got["slider_changes_colours"] is True
    assert got["wave_title"] == f"{vessels[0]} at its midpoint"
    assert got["wave_points"] == min(len(res.t), 400)
    shot = tmp_path / "page.png"
    _browser(url, "--window-size=700,1000", f"--screenshot={shot}")
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20_000

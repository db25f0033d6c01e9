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
                 "--dx", "0.01",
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


HOSTILE = "</script><script>document.title=String.fromCharCode(80,87,78)</script>"
HOSTILE_IMG = "<img src=x onerror=\"document.title='PWN'\">"


def _hostile_page(page, tmp_path, monkeypatch, escape=True):
    """The B4 page with a hostile vessel id, network name and summary entry put into what
    the page draws (names the loader would refuse: this is the writer's own defence)."""
    from vesselnet.app import page as pg
    real = pg.page_data

    def data(res):
        d = real(res)
        d["name"] = HOSTILE_IMG + HOSTILE
        d["vessels"][0]["id"] = HOSTILE
        d["vessels"][1]["id"] = HOSTILE_IMG
        d["summary"][HOSTILE_IMG] = HOSTILE
        return d
    monkeypatch.setattr(pg, "page_data", data)
    if not escape:                   # the JSON as it was written before: CSP must still hold
        monkeypatch.setattr(pg, "script_json", lambda obj: json.dumps(obj))
    out = tmp_path / "hostile.html"
    pg.write_page(vn.Results.load(page), out)
    return out


def _dom(path):
    r = _browser(path.as_uri() + "#selftest", "--dump-dom", "--disable-background-networking",
                 "--no-first-run", "--disable-component-update", "--disable-sync")
    return r.stdout, r.stderr


def _title(dom):
    """The document's title as the browser left it (the head's <title>)."""
    return re.search(r"<head>.*?<title>(.*?)</title>", dom, re.S).group(1)


def _selftest(dom):
    import html
    m = re.search(r'<pre id="selftest">([^<]*)</pre>', dom)
    return json.loads(html.unescape(m.group(1))) if m and m.group(1) else None


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium (Debian package 'chromium')")
def test_a_hostile_page_runs_no_injected_script(page, tmp_path, monkeypatch):
    dom, err = _dom(_hostile_page(page, tmp_path, monkeypatch))
    got = _selftest(dom)
    assert got is not None, err[-2000:]                 # the page's own script ran through
    assert _title(dom) == got["title"] == "vesselnet results"
    assert got["scripts"] == 1 and got["images"] == 0 and dom.count("<script") == 1
    assert "<img" not in dom                             # every name is text (&lt;img ...)
    # the names are shown as they are: the clicked vessel's title is the hostile id
    assert got["vessels"] == 3 and got["wave_title"] == f"{HOSTILE} at its midpoint"


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium (Debian package 'chromium')")
def test_the_content_security_policy_alone_stops_a_script_breakout(page, tmp_path, monkeypatch):
    # with the JSON unescaped, the </script> in the id ends the page's script and opens the
    # file's own, and the <img onerror> becomes an element: the policy (only the page's
    # own script, by its hash; no inline handlers) keeps both from running ...
    path = _hostile_page(page, tmp_path, monkeypatch, escape=False)
    dom, err = _dom(path)
    assert dom.count("<script") > 1 and "<img" in dom     # the breakout happened
    assert _title(dom) == "vesselnet results", err[-2000:]
    # ... and without the policy the same file's script does run (the check can fail)
    bare = tmp_path / "bare.html"
    bare.write_text(re.sub(r'<meta http-equiv="Content-Security-Policy"[^>]*>', "",
                           path.read_text()))
    dom, err = _dom(bare)
    assert _title(dom) == "PWN", err[-2000:]

"""The figures of `vesselnet run`, drawn by a helper process that gets ready during the run.

Importing matplotlib and drawing the first figure (fonts, renderer) take about 0.3 s, as
long as the whole simulation of a small network.  `vesselnet run` starts this module as a
second process before it simulates: on a second core it imports matplotlib and the figure
code and draws a throw-away figure while the run computes, then waits for the results
folder's path on stdin, draws the figures of :func:`figure_jobs` from the saved files (two
at a time, on two processes) and exits.  The run waits for it (the figures exist when the
command returns) and draws them itself when the helper could not be started or failed,
so a missing helper costs time, never figures.  Long runs (see worth_a_helper) draw their
figures themselves: the 0.3 s would not show, the helper's memory would.
"""
from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

HELPER_TIMEOUT_S = 300          # drawing takes well under a second; a hung helper is killed
# a helper for runs up to this many cell-cycles (about 10 s here): it holds ~130 MB while
# it waits, which a long run should not carry for the 0.3 s it would save at its end
HELPER_MAX_CELL_CYCLES = 10_000


def worth_a_helper(network, cycles: int, dx=None) -> bool:
    """Whether a run of `cycles` cycles of network (at mesh size dx [m], or the file's
    mesh) is short enough for the figure helper to pay."""
    vessels = network.validate()._validated["vessels"]
    if dx:
        cells = sum(max(1, round(float(v["length"]) / dx)) for v in vessels)
    else:
        cells = sum(int(v["ncells"]) for v in vessels)
    return cells * max(int(cycles), 1) <= HELPER_MAX_CELL_CYCLES


def figure_jobs(res, out) -> list:
    """The figures of a run, as (path, draw) pairs: waveforms.png and network.png (a run
    with vessels), heart.png (drawn only for a run with a heart chamber: else draw gives
    None)."""
    from .netplot import network_picture
    from .plot import heart, waveforms
    out = Path(out)
    jobs = []
    if res.labels:
        jobs.append((out / "waveforms.png", lambda p: waveforms(res, p)))
        jobs.append((out / "network.png", lambda p: network_picture(res, p)))
    jobs.append((out / "heart.png", lambda p: heart(res, p)))
    return jobs


def run_figures(res, out) -> list[Path]:
    """Draw the figures of a run into out; returns their paths."""
    done = []
    for path, draw in figure_jobs(res, out):
        if draw(path) is not None:
            done.append(path)
    return done


def _draw_split(jobs) -> int:
    """Draw jobs on two processes (fork: the network picture beside the waveforms);
    0 when all were drawn."""
    if len(jobs) < 2 or not hasattr(os, "fork"):
        for path, draw in jobs:
            draw(path)
        return 0
    pid = os.fork()
    if pid == 0:                                   # the child: every second figure
        code = 1
        try:
            for path, draw in jobs[1::2]:
                draw(path)
            code = 0
        finally:
            os._exit(code)
    for path, draw in jobs[0::2]:
        draw(path)
    _, status = os.waitpid(pid, 0)
    return 0 if status == 0 else 1


class FigureHelper:
    """A helper process started now; draw(res, out) has it draw the figures of out."""

    def __init__(self, enabled: bool = True):
        self.proc = None
        if not enabled or os.environ.get("VESSELNET_FIGURE_HELPER", "1") == "0":
            return
        try:
            # its output is not read: a helper that fails exits non-zero, and the run then
            # draws the figures itself, where any error shows
            self.proc = subprocess.Popen([sys.executable, "-m", __name__],
                                         stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL, text=True)
        except OSError:
            self.proc = None

    def draw(self, res, out) -> str:
        """Draw the run's figures into out (saved results); "helper" when the helper drew
        them, "here" when this process had to."""
        proc, self.proc = self.proc, None
        if proc is not None:
            try:
                proc.communicate(f"{Path(out).resolve()}\n", timeout=HELPER_TIMEOUT_S)
                if proc.returncode == 0:
                    return "helper"
            except (OSError, ValueError, subprocess.TimeoutExpired):
                proc.kill()
                proc.wait()
        run_figures(res, out)
        return "here"

    def close(self) -> None:
        """Stop a helper that will not be asked to draw (a failed or interrupted run)."""
        proc, self.proc = self.proc, None
        if proc is not None:
            proc.kill()
            proc.wait()


def main() -> int:
    """The helper: get ready, then draw the figures of the folder named on stdin."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1))       # fonts and renderer loaded now, too
    ax.plot([0, 1], [0, 1], label="x")
    ax.set(xlabel="t", title="warm-up")
    ax.legend()
    fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)

    from ..run.results import Results
    from . import netplot, plot  # noqa: F401
    line = sys.stdin.readline().strip()
    if not line:                       # the run ended without results
        return 0
    return _draw_split(figure_jobs(Results.load(line), line))


if __name__ == "__main__":
    try:
        code = main()
    except BaseException:                  # noqa: BLE001 (reported, then the exit below)
        import traceback
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    # the figures are written and closed and Taichi was never started here: nothing is left
    # to clean up, and the interpreter's teardown of matplotlib and taichi took 0.13 s
    os._exit(code)

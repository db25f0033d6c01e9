"""The figures of `vesselnet run`, drawn by a helper process that gets ready during the run.

Importing matplotlib and laying out the first figure take about 0.3 s, as long as the
whole simulation of a small network.  `vesselnet run` starts this module as a second
process before it simulates: on a second core it imports matplotlib and the figure code
while the run computes, then waits for the results folder's path on stdin, draws the
figures of :func:`run_figures` from the saved files and exits.  The run waits for it
(the figures exist when the command returns) and draws them itself when the helper could
not be started or failed, so a missing helper costs time, never figures.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HELPER_TIMEOUT_S = 300          # drawing takes well under a second; a hung helper is killed


def run_figures(res, out) -> list[Path]:
    """The figures of a run: waveforms.png and network.png (a run with vessels) and
    heart.png (a run with a heart); returns their paths."""
    from .netplot import network_picture
    from .plot import heart, waveforms
    out = Path(out)
    done = []
    if res.labels:
        done.append(waveforms(res, out / "waveforms.png"))
        network_picture(res, out / "network.png")
        done.append(out / "network.png")
    pv = heart(res, out / "heart.png")
    if pv is not None:
        done.append(pv)
    return done


class FigureHelper:
    """A helper process started now; draw(res, out) has it draw the figures of out."""

    def __init__(self):
        self.proc = None
        if os.environ.get("VESSELNET_FIGURE_HELPER", "1") == "0":
            return
        try:
            self.proc = subprocess.Popen([sys.executable, "-m", __name__],
                                         stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.PIPE, text=True)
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
    import matplotlib.pyplot  # noqa: F401 (imported now, while the run computes)

    from ..run.results import Results
    from . import netplot, plot  # noqa: F401
    line = sys.stdin.readline().strip()
    if not line:                       # the run ended without results
        return 0
    run_figures(Results.load(line), line)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Start-up: the wall time of a whole `vesselnet run` process, warm offline cache.

    python benchmarks/startup.py [--rounds 5] [--against DIR ...] [--json]

Each round runs `vesselnet run networks/boileau_b2_carotid.json --cycles 5 --quiet` (the
command of the start-up target: import, network, kernels from Taichi's offline cache, 5
cycles of 63 cells, results and figures) as a fresh process from an empty temporary
directory, with this checkout first on PYTHONPATH; with --against, the same command with
each given checkout instead (e.g. `git worktree add /tmp/old <commit>`), the checkouts
alternating within every round, so that a slow phase of a shared machine hits all of
them.  One unmeasured run per checkout first fills the offline cache.  Also reported:
`import vesselnet` alone, a process that only imports.

Timing on a 2-core machine is noisy: run nothing else meanwhile and compare the ranges
and medians, not single figures.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NETWORK = str(ROOT / "networks" / "boileau_b2_carotid.json")
RUN = ["run", NETWORK, "--cycles", "5", "--quiet"]
IMPORT = ["-c", "import vesselnet"]


def command(checkout: Path, args: list[str]) -> list[str]:
    """python arguments: args as they are, or (RUN) the command line's main of that
    checkout, as the `vesselnet` script calls it (vesselnet.app.cli, vesselnet.cli in
    checkouts before the app layer)."""
    if args is not RUN:
        return args
    mod = "vesselnet.app.cli" if (checkout / "vesselnet" / "app" / "cli.py").exists() \
        else "vesselnet.cli"
    return ["-c", f"import sys; from {mod} import main; sys.exit(main(sys.argv[1:]))", *args]


def timed(checkout: Path, args: list[str]) -> float:
    """Wall seconds of one `python ARGS` process with checkout first on PYTHONPATH."""
    env = dict(os.environ, PYTHONPATH=str(checkout))
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, *command(checkout, args),
                               *(["--out", tmp + "/out"] if args is RUN else [])],
                              cwd=tmp, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{checkout}: {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--against", nargs="*", default=[], metavar="DIR",
                    help="other checkouts to time in the same rounds (alternating)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    checkouts = [ROOT] + [Path(d).resolve() for d in args.against]
    for c in checkouts:                                   # warm the offline cache
        timed(c, RUN)
    runs = {str(c): [] for c in checkouts}
    imports = {str(c): [] for c in checkouts}
    for _ in range(args.rounds):
        for c in checkouts:
            runs[str(c)].append(timed(c, RUN))
            imports[str(c)].append(timed(c, IMPORT))
    out = {"command": f"vesselnet run {NETWORK} --cycles 5 --quiet", "rounds": args.rounds,
           "checkouts": {c: {"run_s": [round(x, 3) for x in runs[c]],
                             "run_median_s": round(statistics.median(runs[c]), 3),
                             "import_s": [round(x, 3) for x in imports[c]],
                             "import_median_s": round(statistics.median(imports[c]), 3)}
                         for c in runs}}
    if len(checkouts) > 1:
        base = statistics.median(runs[str(ROOT)])
        out["median_ratio_to_this"] = {c: round(statistics.median(runs[c]) / base, 3)
                                       for c in runs if c != str(ROOT)}
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        for c, r in out["checkouts"].items():
            print(f"{c}\n  run    {r['run_s']}  median {r['run_median_s']} s\n"
                  f"  import {r['import_s']}  median {r['import_median_s']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

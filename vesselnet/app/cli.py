"""Command line: ``vesselnet info|run|check|report|plot|view|export|import|bench|sweep|calibrate|riemann``.

  info      versions and backend
  run       simulate a network over cardiac cycles; results and figures in a folder
  check     validate a network and print what it holds
  plot      figures of a results folder
  view      a self-contained results page (index.html) of a results folder
  export    ParaView files of a results folder; a network as an openBF model or svOneDSolver deck
  import    a model of another code (openBF, svOneDSolver, a centerline) as a network file
  bench     validation against Boileau et al. 2015 and the whole-body networks
  sweep     an ensemble of variants of a network, run together
  design    a cohort design (SALib) for sweep; analyze: its sensitivity indices
  calibrate terminal R and C scaled until the network hits measured pressures
  riemann   one of the paper's Riemann problems

Exit codes: 0 success; 1 a run failed (non-physical state, junction failure); 2 bad input
or usage.  Errors are one line on stderr.
"""
from __future__ import annotations

import argparse
import json
import sys
import warnings

from .cli_check import add_check_parser, cells_per_wavelength_option
from .cli_cohort import add_cohort_parsers, cfl_option, checked_cfl, files_dir_option
from .cli_interop import add_interop_parsers, export_network
from .cli_report import add_report_parser


def _info(args):
    import taichi as ti

    from .. import __version__, backend
    arch = backend.init(args.arch)
    n = backend.cpu_threads()
    threads = f", {n} CPU thread{'s' if n > 1 else ''}" if arch == "cpu" else ""
    print(f"vesselnet {__version__}  (taichi {'.'.join(map(str, ti.__version__))}, arch {arch}, f64"
          f"{threads})")
    from ..bundled import network_names, networks_dir
    print(f"bundled networks ({networks_dir()}): {', '.join(network_names())}")
    return 0


def _riemann(args):
    import numpy as np

    from .. import backend
    from ..reference import paper
    from ..solver import Solver
    backend.init(args.arch)
    if args.problem not in paper.RP_DATA:
        raise ValueError(f"unknown Riemann problem {args.problem!r}; choose from {sorted(paper.RP_DATA)}")
    case = "" if args.problem == "RP1" else args.case
    s = Solver(paper.rp_vessel(args.problem, case, args.ncells), weno_eps=1e-14)
    info = s.run(paper.RP_DATA[args.problem]["t_end"])
    st = s.state()
    out = {"problem": args.problem, "case": case, "ncells": args.ncells, "steps": info.steps,
           "wall_s": info.wall_s}
    if args.problem != "RP1" and case == "a":
        Ae, ue, pe = paper.rp_exact_cell_averages(args.problem, args.ncells)
        out["L1"] = {"A": paper.relative_l1(st["A"], Ae), "u": paper.relative_l1(st["u"], ue),
                     "p": paper.relative_l1(st["p"], pe)}
    elif args.problem == "RP1":
        v = s.vessels[0]
        out["max_abs_u"] = float(np.max(np.abs(st["u"])))
        out["max_rel_dp"] = float(np.max(np.abs(st["p"] - v["p"]) / v["p"]))
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{args.problem}{case}: Nx = {args.ncells}, {info.steps} steps, {info.wall_s:.2f} s")
        for k, v in out.items():
            if isinstance(v, dict):
                print(f"  {k}: " + ", ".join(f"{a} {b:.3e}" for a, b in v.items()))
            elif k.startswith("max"):
                print(f"  {k}: {v:.3e}")
    return 0


def _run(args):
    import time
    from pathlib import Path

    from ..network import load_network
    from ..run.simulate import cycles_asked, simulate
    from .figure_worker import FigureHelper, worth_a_helper
    opts = dict(cycles=args.cycles, until_periodic=args.until_periodic, tol_mmHg=args.tol,
                sample_rate=args.sample_rate, snapshots=args.snapshots, dx=args.dx,
                cells_per_wavelength=args.cells_per_wavelength, cfl=checked_cfl(args.cfl),
                multirate=False if args.single_rate else "auto")
    if args.resume:
        if args.network:
            raise ValueError("--resume DIR continues the network recorded in DIR's checkpoint; "
                             "give no network")
        out = Path(args.out) if args.out else Path(args.resume)
        net, opts, every = resume_options(Path(args.resume) / CHECKPOINT, args)
    else:
        if not args.network:
            raise ValueError("run needs a network file (or a bundled network's name), or --resume DIR")
        net = load_network(args.network, files_dir=args.files_dir)
        out = Path(args.out) if args.out else default_out(net.name)
        every = args.checkpoint_every
    t0 = time.perf_counter()
    ck = out / CHECKPOINT if every else None
    # a short run: a helper imports matplotlib on another core meanwhile
    figures = FigureHelper(worth_a_helper(net, cycles_asked(net, opts["cycles"]), opts["dx"]))
    target = _accuracy_target(args)
    try:
        if target is not None:
            from ..run.refine import simulate_to_accuracy
            for key in ("dx", "cells_per_wavelength", "until_periodic"):
                opts.pop(key)
            res = simulate_to_accuracy(net, target, arch=args.arch, progress=not args.quiet,
                                       **opts)
        else:
            res = simulate(net, arch=args.arch, progress=not args.quiet, checkpoint=ck,
                           checkpoint_every=every or 1, resume=bool(args.resume), **opts)
    except KeyboardInterrupt:
        figures.close()
        where = (f"; the last checkpoint is in {out}/ (vesselnet run --resume {out})"
                 if ck is not None and ck.exists() else "")
        print(f"vesselnet: interrupted{where}", file=sys.stderr)
        return 130
    except BaseException:
        figures.close()
        raise
    res.save(out)
    figures.draw(res, out)
    s = res.summary
    mr = s.get("multirate", {})
    every = (f", each vessel every {'/'.join(mr['vessels_per_rate'])} of them" if mr.get("on")
             and len(mr["vessels_per_rate"]) > 1 else "")
    mesh = s.get("mesh", {})
    how = (f" ({mesh['cells_per_wavelength']:g} per wavelength of harmonic {mesh['harmonics']})"
           if mesh.get("rule") == "pulse" else "")
    cfl = f" at CFL {s['cfl']:g}" if "cfl" in s else ""          # a 0D network has none
    print(f"{net.name}: {s['cycles']} cycles, {s['steps']} steps (dt {s['dt_s']:.3g} s{cfl}"
          f"{every}), "
          f"{s['cells']} cells{how}, {time.perf_counter() - t0:.1f} s wall "
          f"({s['wall_s_per_cycle']:.3g} s per cycle)")
    acc = s.get("mesh_by_accuracy")
    if acc is not None:
        est = acc["estimated_error"]
        print(f"  mesh by accuracy: {acc['cells_per_wavelength']:g} cells per wavelength "
              f"({s['cells']} cells) after {len(acc['meshes'])} "
              f"meshes, estimated pressure error {100 * est:.3g}% (median over the recorded "
              f"points; target {100 * acc['target']:g}%"
              + ("" if acc["reached"] else ", NOT reached at the finest mesh tried") + ")")
    last = s["change_mmHg"][-1]
    if last is None:
        print("  periodicity: one cycle only, nothing to compare it with (run 2 or more)")
    else:
        print(f"  periodicity: last change {last:.4g} mmHg "
              f"({'below' if s['periodic'] else 'above'} {s['tol_mmHg']} mmHg)")
    for msg in s.get("warnings", []):
        print(f"  warning: {msg}")
    for ch, h in s.get("heart", {}).items():
        print(f"  {ch}: stroke volume {h['SV_mL']:.1f} mL (EDV {h['EDV_mL']:.1f}, ESV "
              f"{h['ESV_mL']:.1f}), ejection fraction {h['EF']:.2f}, output {h['CO_L_min']:.2f} "
              f"L/min, peak pressure {h['P_max_mmHg']:.1f} mmHg")
    if "blood_volume_mL" in s:
        print(f"  blood volume {s['blood_volume_mL']:.1f} mL (relative drift "
              f"{s['blood_volume_drift']:.2g})")
    for v, ss, n in res.labels:
        if n not in ("inlet", "mid", "outlet"):
            st = res.stats(v, ss)
            print(f"  {n:<10} {v}@{ss:g}: P {st['P_sys_mmHg']:.1f}/{st['P_dia_mmHg']:.1f} mmHg "
                  f"(mean {st['P_mean_mmHg']:.1f}), mean Q {st['Q_mean_mLs']:.2f} mL/s")
    print(f"  results in {out}/")
    return 0


def _accuracy_target(args):
    """--accuracy as a fraction (None without it); the options it cannot go with refused."""
    if args.accuracy is None:
        return None
    from ..run.refine import parse_accuracy
    for flag, value in (("--dx", args.dx), ("--cells-per-wavelength", args.cells_per_wavelength),
                        ("--until-periodic", args.until_periodic or None),
                        ("--resume", args.resume), ("--checkpoint-every", args.checkpoint_every)):
        if value is not None:
            raise ValueError(f"--accuracy chooses the mesh over several runs of equal cycles; "
                             f"it does not go with {flag}")
    return parse_accuracy(args.accuracy)


CHECKPOINT = "checkpoint.npz"
RESULTS = "results"


def default_out(name):
    """results/<a slug of the network's name>: never outside results/, whatever the name
    (the schema already refuses names that are paths; this holds for any string)."""
    from pathlib import Path

    from ..names import slug
    return Path(RESULTS) / slug(name)



def resume_options(path, args):
    """(network, simulate options, checkpoint_every) recorded in a checkpoint; --cycles,
    --until-periodic and --tol may change, the options that shape the run may not."""
    from ..network import Network
    from ..run.checkpoint import read_checkpoint
    if not path.exists():
        raise ValueError(f"{path}: no checkpoint here (run with --checkpoint-every N first)")
    m = read_checkpoint(path)["meta"]
    for flag, value in (("--sample-rate", args.sample_rate), ("--dx", args.dx),
                        ("--cells-per-wavelength", args.cells_per_wavelength),
                        ("--snapshots", args.snapshots or None), ("--cfl", args.cfl)):
        if value is not None:
            raise ValueError(f"{flag} cannot change on --resume (the checkpoint fixes it)")
    o = m["options"]
    net = Network.from_dict(m["network"])
    opts = dict(cycles=args.cycles if args.cycles is not None else m["cycles_asked"],
                until_periodic=args.until_periodic or m["until_periodic"],
                tol_mmHg=args.tol if args.tol is not None else m["tol_mmHg"],
                sample_rate=o["sample_rate"], snapshots=o["snapshots"], dx=o["dx"],
                cfl=o.get("cfl"), multirate=o.get("multirate", False))
    return net, opts, args.checkpoint_every or m["checkpoint_every"]


def _plot(args):
    from pathlib import Path

    from ..names import slug
    from ..run.results import Results
    from .netplot import network_picture
    from .plot import heart, spacetime, waveforms
    folder = Path(args.results)
    if (folder / "summary.csv").exists() and not (folder / "results.npz").exists():
        from .ensplot import sweep_figures          # a sweep folder
        for f in sweep_figures(folder):
            print(f)
        return 0
    res = Results.load(args.results)
    out = Path(args.results)
    if res.labels:
        print(waveforms(res, out / "waveforms.png"))
    pv = heart(res, out / "heart.png")
    if pv is not None:
        print(pv)
    if args.network and res.labels:
        path = out / ("network.png" if args.color == "pulse_pressure" else f"network_{args.color}.png")
        network_picture(res, path, args.color)
        print(path)
    if args.vessel:
        print(spacetime(res, args.vessel, out / f"spacetime_{slug(args.vessel)}_{args.quantity}.png",
                        args.quantity))
    return 0


def _need_vessels(res, folder) -> None:
    """ValueError for the results of a network without vessels (nothing to draw in space)."""
    if not res.labels:
        raise ValueError(f"{folder}: the network has no vessels (a 0D model); its figures are "
                         f"heart.png (vesselnet plot {folder}) and waveforms.csv")


def _view(args):
    from pathlib import Path

    from ..run.results import Results
    from .page import write_page
    res = Results.load(args.results)
    _need_vessels(res, args.results)
    path = write_page(res, Path(args.results) / "index.html")
    kb = path.stat().st_size / 1024
    print(f"{path} ({kb:.0f} kB; open it in a browser: no server, no internet needed)")
    return 0


def _export(args):
    from pathlib import Path

    from ..run.results import Results
    from .export import export_vtk
    if args.openbf or args.svonedsolver or args.svzerod:
        return export_network(args)
    if not args.vtk:
        raise ValueError("export needs a format: --vtk (ParaView .vtp files and a .pvd of a "
                         "results folder), --openbf (a network as an openBF model), "
                         "--svonedsolver (a network as an svOneDSolver deck) or --svzerod (a "
                         "network or a results folder as an svZeroDSolver model)")
    res = Results.load(args.results)
    _need_vessels(res, args.results)
    out = Path(args.out) if args.out else Path(args.results) / "vtk"
    files = export_vtk(res, out, every=args.every)
    print(f"{len(files)} frames in {out}/ (open {out / 'results.pvd'} in ParaView)")
    return 0


def _bench(args):
    from . import bench
    if args.suite == "closed-loop":
        from . import bench_closed
        bench_closed.main(as_json=args.json, dx=args.dx)
        return 0
    if args.suite != "boileau":
        raise ValueError(f"unknown benchmark suite {args.suite!r}; available: boileau, closed-loop")
    bench.main(args.cases, data=args.data, as_json=args.json, out=args.out, dx=args.dx)
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line on stderr, like the errors."""
    print(f"vesselnet: warning: {message}", file=sys.stderr)


def bench_cases() -> list:
    """The case names of 'vesselnet bench boileau'."""
    from .bench import ALL_CASES
    return list(ALL_CASES)


def main(argv=None) -> int:
    """The vesselnet command; returns the exit code (0, 1 a failed run, 2 bad input)."""
    ap = argparse.ArgumentParser(prog="vesselnet", description="1D blood flow with viscoelastic walls")
    ap.add_argument("--arch", choices=["cpu", "cuda"], default=None, help="Taichi backend (default cpu)")
    ap.add_argument("--threads", type=int, default=None,
                    help="CPU threads (default: VESSELNET_THREADS, else the CPUs this process may use)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("info", help="versions and backend")
    p.set_defaults(func=_info)
    p = sub.add_parser("run", help="simulate a network over cardiac cycles")
    p.add_argument("network", nargs="?", default=None,
                   help="network JSON file, or the name of a bundled network (vesselnet info "
                        "lists them); not with --resume")
    p.add_argument("--cycles", type=int, default=None, help="cycles (default: the file's, else 10)")
    p.add_argument("--until-periodic", action="store_true",
                   help="stop when the change between cycles is below --tol")
    p.add_argument("--tol", type=float, default=None, help="periodicity tolerance [mmHg]")
    p.add_argument("--sample-rate", type=float, default=None, help="samples per second (default 1000)")
    p.add_argument("--snapshots", action="store_true", help="record every cell (space-time plots)")
    p.add_argument("--dx", type=float, default=None, help="mesh size [m] for every vessel")
    p.add_argument("--accuracy", default=None, metavar="ERR",
                   help="choose the mesh by the error it gives: double the pulse mesh's cells "
                        "per wavelength from 7.5 (every dx halved) until the estimated "
                        "pressure error (median over the recorded points, RMS over the last "
                        "cycle / pulse pressure) is at most ERR, e.g. 0.5%% "
                        "(docs/performance.md); not with --dx or --cells-per-wavelength")
    cells_per_wavelength_option(p)
    p.add_argument("--single-rate", action="store_true",
                   help="one time step for every cell (the smallest) instead of each vessel "
                        "its own (multirate, the default)")
    cfl_option(p)
    p.add_argument("--out", default=None,
                   help="output folder (default results/NAME, NAME the network's name as a "
                        "folder name)")
    files_dir_option(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--checkpoint-every", type=int, default=None, metavar="N",
                   help="write the whole state to OUT/checkpoint.npz every N cycles")
    p.add_argument("--resume", default=None, metavar="DIR",
                   help="continue the run whose checkpoint is in DIR (to its --cycles, or more)")
    p.set_defaults(func=_run)
    add_report_parser(sub)
    add_check_parser(sub)
    p = sub.add_parser("plot", help="figures of a results folder")
    p.add_argument("results", help="folder written by 'vesselnet run' (or by 'vesselnet sweep': "
                                    "box plots of the outputs per probe, outputs against the "
                                    "varied parameters)")
    p.add_argument("--vessel", default=None, help="vessel for a space-time picture (needs --snapshots)")
    p.add_argument("--quantity", default="P", choices=["P", "Q", "A"])
    p.add_argument("--network", action="store_true",
                   help="the network as a picture, each vessel coloured by --color")
    p.add_argument("--color", default="pulse_pressure",
                   choices=["pulse_pressure", "mean_pressure", "mean_flow", "pwv"],
                   help="quantity of the network picture (at each vessel's midpoint)")
    p.set_defaults(func=_plot)
    p = sub.add_parser("view", help="a self-contained results page RESULTS/index.html")
    p.add_argument("results", help="folder written by 'vesselnet run' (with --snapshots: every cell)")
    p.set_defaults(func=_view)
    p = sub.add_parser("export", help="ParaView files of a results folder; a network as an "
                                      "openBF model or an svOneDSolver deck")
    p.add_argument("results", help="folder written by 'vesselnet run' (with --openbf or "
                                   "--svonedsolver: a network "
                                   "file or a bundled network's name)")
    p.add_argument("--vtk", action="store_true", help="one .vtp per saved time and a .pvd")
    p.add_argument("--openbf", action="store_true",
                   help="the network as openBF's YAML and inflow file (elastic arteries, one "
                        "flow inlet, RCR and reflection outlets)")
    p.add_argument("--svonedsolver", action="store_true",
                   help="the network as an svOneDSolver deck (.in, CGS: elastic walls with the "
                        "arterial or Olufsen law, one inlet, RCR and resistance outlets)")
    p.add_argument("--svzerod", action="store_true",
                   help="the network, or a results folder's network at its run's mean "
                        "pressures, as an svZeroDSolver model (JSON, CGS: a BloodVessel block "
                        "per vessel, junctions, the inflow, RCR and resistance outlets)")
    p.add_argument("--cycles", type=int, default=10,
                   help="--svzerod: cardiac cycles of the svZeroDSolver run (default 10)")
    files_dir_option(p)
    p.add_argument("--every", type=int, default=None,
                   help="every N-th sample of the cycle (default: about 50 frames)")
    p.add_argument("--out", default=None,
                   help="output folder (default RESULTS/vtk; with --openbf NAME_openbf); with "
                        "--svonedsolver the deck file (default NAME.in), with --svzerod the "
                        "JSON file (default NAME_svzerod.json)")
    p.add_argument("-o", dest="out_file", default=None, metavar="FILE",
                   help="the file to write (--svonedsolver, --svzerod); as --out")
    p.set_defaults(func=_export)
    add_interop_parsers(sub)
    cases = " ".join(bench_cases())
    p = sub.add_parser("bench", help=f"validation: 'bench boileau [{cases}]', 'bench closed-loop'")
    p.add_argument("suite", choices=["boileau", "closed-loop"],
                   help="boileau (Boileau et al. 2015) or closed-loop (regazzoni2020 against the "
                        "circulation package; adan56_closed_loop until periodic)")
    p.add_argument("cases", nargs="*", help=f"{cases} (default all)")
    p.add_argument("--data", default=None, help="folder holding data_raw/ (default ../shared)")
    p.add_argument("--dx", type=float, default=None, help="mesh size [m] for every vessel")
    p.add_argument("--out", default=None, help="output folder (default results/boileau)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_bench)
    add_cohort_parsers(sub)
    p = sub.add_parser("riemann", help="run a Riemann problem of the paper (Tables 2-3)")
    p.add_argument("problem", help="RP1 .. RP5")
    p.add_argument("--case", default="a", choices=["a", "b", "c"])
    p.add_argument("--ncells", type=int, default=100)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_riemann)
    args = ap.parse_args(argv)
    warnings.showwarning = _show_warning
    try:
        if args.threads is not None or args.arch is not None:
            from .. import backend
            backend.init(args.arch, threads=args.threads)
        return args.func(args)
    except BrokenPipeError:          # output piped into head & co.: stop quietly
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except ValueError as exc:
        print(f"vesselnet: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:      # SimulationError
        print(f"vesselnet: run failed: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

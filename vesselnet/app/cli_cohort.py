"""Command line, the cohort commands: ``vesselnet sweep|calibrate|design|analyze``
(registered by add_cohort_parsers into the parser of app/cli.py)."""
from __future__ import annotations

import sys


def _sweep(args):
    from pathlib import Path

    from ..network import load_network
    from ..run.cohort import simulate_ensemble
    from ..run.variants import read_variants
    net = load_network(args.network, files_dir=args.files_dir)
    variants = read_variants(args.variants)
    cfl = checked_cfl(args.cfl)
    lanes = args.lanes
    if lanes != "auto":
        try:
            lanes = int(lanes)
        except ValueError:
            raise ValueError(f"--lanes must be auto, 0 or an integer >= 2, got {lanes!r}") from None
    engine = "in-process" if args.workers == 0 and not args.scheduler else "dask"
    if engine == "dask":
        try:
            import distributed  # noqa: F401  (present?)
        except ImportError:
            if args.scheduler or args.workers:
                raise ImportError("--workers/--scheduler need the cohort extra: pip install "
                                  "\"vesselnet[cohort]\"") from None
            print("vesselnet: dask is not installed (pip install \"vesselnet[cohort]\"): "
                  "running the sweep in this process", file=sys.stderr)
            engine = "in-process"
    if engine == "dask":
        from ..run.cohort import close_client, make_client, sweep
        client = make_client(workers=args.workers or None, threads_per_worker=args.threads_per_worker,
                             scheduler=args.scheduler)
        try:
            res = sweep(net, variants, Path(args.out), client=client, cycles=args.cycles,
                        dx=args.dx, sample_rate=args.sample_rate, waveforms=args.waveforms,
                        lanes=lanes, multirate=args.multirate, resume=args.resume,
                        progress=not args.quiet, arch=args.arch, cfl=cfl)
        finally:
            close_client(client)           # a running scheduler (--scheduler) stays up
        out = Path(args.out)
    else:
        if args.resume:
            raise ValueError("--resume needs the Dask engine (the default; not --workers 0)")
        res = simulate_ensemble(net, variants, cycles=args.cycles, dx=args.dx,
                                sample_rate=args.sample_rate, waveforms=args.waveforms,
                                progress=not args.quiet, arch=args.arch, lanes=lanes,
                                multirate=args.multirate, cfl=cfl)
        out = res.save(Path(args.out))
    s = res.summary
    lanes = sorted(set(s["lanes"]))
    print(f"{net.name}: {s['members']} members in {s['batches']} batch(es) [{engine}] "
          f"({'lanes ' + '/'.join(map(str, lanes)) if any(lanes) else 'no lanes'}"
          f"{', multirate' if s.get('multirate') else ''}), {s['cells']} cells, {s['steps']} steps, "
          f"{s['wall_s']:.1f} s ({s['member_cycles_per_s']:.2f} member-cycles/s); "
          f"summary in {out}/summary.csv")
    if s["failed"]:
        print(f"{s['failed']} member(s) failed (blow-up or node failure) and were left out of "
              f"their batch: see the status and error columns of summary.csv")
    return 0


def _calibrate(args):
    import json
    from pathlib import Path

    from ..files import write_atomic
    from ..names import slug
    from ..network import load_network
    from ..run.calibrate import calibrate, parse_target
    net = load_network(args.network, files_dir=args.files_dir)
    if args.healthy:
        return _calibrate_healthy(args, net)
    targets = {}
    if args.targets:
        try:
            raw = json.loads(Path(args.targets).read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"{args.targets}: cannot read the targets ({exc})") from None
        for name, t in raw.items():
            if name == "co_L_min":
                args.co = float(t) if args.co is None else args.co
                continue
            if not isinstance(t, dict) or not set(t) <= {"sys", "dia", "mean"}:
                raise ValueError(f"{args.targets}: target {name!r} must be an object of sys, "
                                 f"dia and/or mean [mmHg], got {t!r}")
            targets[name] = {k: float(v) for k, v in t.items()}
    for text in args.target or []:
        name, t = parse_target(text)
        targets[name] = t
    out = Path(args.o) if args.o else Path(f"{slug(net.name)}_calibrated.json")

    def show(rnd, base, err):
        print(f"  round {rnd}: R x {base['R']:.4f}" + (f", C x {base['C']:.4f}" if "C" in base else "")
              + f": errors {', '.join(f'{e:+.2f}' for e in err)} mmHg", flush=True)
    cal, rep = calibrate(net, targets, co_L_min=args.co, cycles=args.cycles, dx=args.dx,
                         tol_mmHg=args.tol, on_round=None if args.quiet else show)
    cal.save(out, self_contained=True)       # its waveform files travel inside it
    write_atomic(out.with_suffix(".report.json"), json.dumps(rep, indent=1))
    print(f"{net.name}: {rep['note']}\n  calibrated network in {out} (rounds in "
          f"{out.with_suffix('.report.json')})")
    return 0


def _calibrate_healthy(args, net):
    """calibrate --healthy: the closed loop fitted to a healthy adult (run/calibrate_loop.py)."""
    import json
    from pathlib import Path

    from ..files import write_atomic
    from ..names import slug
    from ..run.calibrate_loop import BANDS, calibrate_healthy
    if args.target or args.targets or args.co is not None:
        raise ValueError("calibrate --healthy fits its own targets (docs/haemodynamics.md); "
                         "--target, --targets and --co are for the Windkessel calibration")
    out = Path(args.o) if args.o else Path(f"{slug(net.name)}_healthy.json")

    def show(k, x, rep, met):
        if args.quiet:
            return
        if rep is None:
            print(f"  run {k}: failed ({met})", flush=True)
            return
        print(f"  run {k}: {sum(met.values())} of {len(BANDS)} in their bands", flush=True)
    d, rep = calibrate_healthy(net, dx=args.dx, max_runs=args.runs, on_run=show)
    write_atomic(out, json.dumps(d, indent=1))
    write_atomic(out.with_suffix(".report.json"), json.dumps(
        {k: v for k, v in rep.items() if k != "report"} | {"figures": rep["report"]}, indent=1,
        default=str))
    print(f"{net.name}: {rep['met']} of {rep['of']} figures in their bands after "
          f"{len(rep['runs'])} runs\n  calibrated network in {out} (runs and figures in "
          f"{out.with_suffix('.report.json')}); check it with vesselnet run {out} "
          f"--until-periodic, then vesselnet report")
    return 0 if rep["met"] == rep["of"] else 1


def _design(args):
    from ..run.design import design_path, write_design
    path, n = write_design(args.kind, args.parameters, args.n, args.o, seed=args.seed)
    print(f"{n} variants in {path} (the design in {design_path(path)}); next: vesselnet sweep "
          f"NETWORK {path} --out DIR, then vesselnet analyze DIR --design {design_path(path)}")
    return 0


def _analyze(args):
    from ..run.design import analyze, write_analysis
    from .ensplot import sensitivity_figure
    res = analyze(args.sweep, args.design)
    csv_path = write_analysis(res, args.sweep)
    png = sensitivity_figure(res, args.sweep)
    for col, per in res.items():
        cells = "  ".join(f"{p} " + " ".join(f"{k} {v[k]:.3f}" for k in ("S1", "ST", "mu_star") if k in v)
                          for p, v in per.items())
        print(f"{col:<28} {cells}")
    print(f"table in {csv_path}, figure in {png}")
    return 0


def files_dir_option(p) -> None:
    """--files-dir: the folder a network's waveform files must lie in."""
    p.add_argument("--files-dir", default=None, metavar="DIR",
                   help="folder the network's waveform files must lie in (default: the "
                        "network file's own folder; files are always named relative to it)")


def cfl_option(p) -> None:
    """--cfl: the CFL number of the time step."""
    p.add_argument("--cfl", type=float, default=None, metavar="C",
                   help="CFL number of the time step, in (0, 1] (default: the file's "
                        "simulation.cfl, else 1 on a network without a 0D part, 0.9 (the "
                        "paper's) with a heart or other 0D part; docs/numerics.md: the error "
                        "and the stability limits measured)")


def checked_cfl(value):
    """--cfl checked here, with the flag named (None: the file's or the default)."""
    from ..solver.timestep import check_cfl
    return None if value is None else check_cfl(value, "--cfl")


def add_cohort_parsers(sub) -> None:
    """The sweep, calibrate, design and analyze subcommands."""
    p = sub.add_parser("sweep", help="run many variants of a network together")
    p.add_argument("network")
    files_dir_option(p)
    p.add_argument("variants", help="CSV: columns among stiffness, radius, length, R, C, period, "
                                    "stroke_volume, tau_r, contractility, aortic_valve_R, "
                                    "venous_C (scale factors) and name")
    p.add_argument("--out", required=True)
    p.add_argument("--cycles", type=int, default=10)
    p.add_argument("--dx", type=float, default=None)
    p.add_argument("--sample-rate", type=float, default=1000.0)
    p.add_argument("--waveforms", action="store_true", help="also write the last-cycle waveforms")
    p.add_argument("--lanes", default="auto",
                   help="members per SIMD vector: auto (8 on the CPU for batches of >= 8 members "
                        "of one mesh), 0 (off) or an integer >= 2")
    p.add_argument("--multirate", action="store_true",
                   help="every vessel with its own time step, at the rates the network itself "
                        "takes (each member alike, in vectors of 8 members): about 2.3x the "
                        "member-cycles per second on ADAN56 at 21 cells per wavelength, less "
                        "on fine meshes (benchmarks/ensemble_rates.py)")
    cfl_option(p)
    p.add_argument("--workers", type=int, default=None,
                   help="Dask LocalCluster worker processes (default: one per CPU / "
                        "--threads-per-worker); 0: run in this process, without Dask")
    p.add_argument("--threads-per-worker", type=int, default=1,
                   help="CPU threads of each worker's kernels (default 1)")
    p.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler (tcp://HOST:8786) instead of a "
                        "LocalCluster")
    p.add_argument("--resume", action="store_true",
                   help="continue a sweep in --out: skip the chunks already written there")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_sweep)
    p = sub.add_parser("calibrate", help="scale terminal resistances and compliances to hit "
                                         "measured pressures")
    p.add_argument("network")
    files_dir_option(p)
    p.add_argument("--target", action="append",
                   help="'PROBE: SYS/DIA' or 'PROBE: mean P' in mmHg (a probe name or a vessel "
                        "id); repeat for several")
    p.add_argument("--targets", default=None,
                   help="JSON file {PROBE: {sys, dia, mean}, ..., co_L_min: CO}")
    p.add_argument("--co", type=float, default=None,
                   help="cardiac output [L/min] (scales a prescribed inflow's stroke volume)")
    p.add_argument("-o", default=None, help="calibrated network file (default NAME_calibrated.json)")
    p.add_argument("--cycles", type=int, default=None, help="cycles per run (default: the file's, else 10)")
    p.add_argument("--dx", type=float, default=None)
    p.add_argument("--tol", type=float, default=0.5, help="target tolerance [mmHg] (0.5)")
    p.add_argument("--healthy", action="store_true",
                   help="a closed loop with a heart: fit heart, blood volume, beds and lungs "
                        "to a healthy adult at rest (docs/haemodynamics.md)")
    p.add_argument("--runs", type=int, default=120,
                   help="with --healthy: at most this many closed-loop runs (120)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_calibrate)
    p = sub.add_parser("design", help="a cohort design (SALib): the variants CSV for sweep")
    p.add_argument("kind", choices=["sobol", "morris", "lhs", "grid"])
    p.add_argument("parameters", help='JSON: {"parameters": {"stiffness": [0.8, 1.2], ...}}')
    p.add_argument("-n", type=int, required=True,
                   help="base sample size (sobol: n (D + 2) members; morris: n (D + 1); lhs: n; "
                        "grid: n levels per parameter)")
    p.add_argument("-o", required=True, help="variants CSV to write (and NAME.design.json beside it)")
    p.add_argument("--seed", type=int, default=1)
    p.set_defaults(func=_design)
    p = sub.add_parser("analyze", help="sensitivity indices of a sweep of a design (SALib)")
    p.add_argument("sweep", help="folder written by vesselnet sweep")
    p.add_argument("--design", required=True, help="the NAME.design.json written by vesselnet design")
    p.set_defaults(func=_analyze)

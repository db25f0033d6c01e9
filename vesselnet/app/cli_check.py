"""Command line: ``vesselnet check NETWORK``, a network validated and what it holds (mesh,
nodes, time step, multirate); and the mesh option that `run` shares with it."""
from __future__ import annotations

from .cli_cohort import files_dir_option


def _check(args):
    from ..model import tubelaw
    from ..network import load_network
    from ..run.simulate import time_step_report
    from ..solver import multirate as MR
    net = load_network(args.network, files_dir=args.files_dir)
    if args.cells_per_wavelength is not None:
        if args.dx is not None:
            raise ValueError("give --dx or --cells-per-wavelength, not both")
        net = net.pulse_meshed(args.cells_per_wavelength)
    lp = net.validate()._validated.get("lumped")
    solver = net.build_solver(dx=args.dx) if net.data["vessels"] else None
    print(f"{args.network}: network {net.name!r} is valid")
    if solver is not None:
        print(f"  vessels   {len(solver.vessels)}  ({sum(v['ncells'] for v in solver.vessels)} cells)")
        print(f"  mesh      {_mesh_line(net, args.dx)}")
    if lp is not None:
        comps = [f"{c.name} ({c.kind})" for c in lp["compartments"]]
        elems = [f"{e.name} ({e.kind}: {e.a} -> {e.b})" for e in lp["elements"]]
        print(f"  lumped    {len(comps)} compartments: {', '.join(comps)}")
        print(f"            {len(elems)} elements: {', '.join(elems)}"
              + ("; a closed loop" if lp["closed"] else ""))
    if solver is None:
        print(f"  period    {net.period:g} s (0D only: stepped on the host)")
        return 0
    roles = {}
    for name, role in net.node_roles().items():
        roles.setdefault(role, []).append(str(name))
    for role in ("inlet", "junction", "join", "outlet", "lumped"):
        names = roles.get(role, [])
        if role == "lumped" and not names:
            continue
        label = "coupled" if role == "lumped" else role + "s"
        print(f"  {label:<10}{len(names)}" + (f"  ({', '.join(names[:8])}{' ...' if len(names) > 8 else ''})" if names else ""))
    print(f"  period    {net.period:g} s")
    own = solver.vessel_time_steps()
    ts = time_step_report(solver, net.period, own)
    freer = sum(d >= 2 * ts["dt_at_rest_s"] for d in own.values())
    print(f"  time step {solver.dt:.4g} s (CFL {solver.cfl}), {net.period / solver.dt:.0f} steps "
          f"per cycle; set by vessel {ts['limited_by']!r} ({freer} of {len(own)} vessels would "
          f"allow twice it or more on their own)")
    print("  multirate " + MR.describe(solver, own))
    if args.verbose:
        for v in solver.vessels:
            c = tubelaw.wave_speed(v["A0"], v["A0"], v["K0"], v["m"], v["n"], v["rho"])
            print(f"    {v['name']:<24} L = {v['length'] * 100:7.2f} cm  cells {v['ncells']:4d}  "
                  f"A0 = {v['A0'].mean() * 1e6:8.3f} mm^2  c0 = {c.mean():6.2f} m/s  "
                  f"own dt {own[v['name']]:.3g} s")
    return 0


def _mesh_line(net, dx) -> str:
    """How the vessels are meshed, in words."""
    from ..network.mesh import ENERGY
    rule = net.validate()._validated["mesh"]
    if dx is not None:
        return f"dx = {dx * 100:g} cm in every vessel (--dx)"
    if rule is None:
        return "the cells the file gives"
    return (f"pulse rule: {rule['cells_per_wavelength']:g} cells per wavelength of harmonic "
            f"{rule['harmonics']} (the inflow's {100 * ENERGY:g}% of energy), a cell "
            f"crossed by the wave in {rule['cell_transit_time_s'] * 1e3:.3g} ms (vessels "
            f"without ncells or dx of their own)")


def cells_per_wavelength_option(p) -> None:
    """--cells-per-wavelength N (run, check)."""
    p.add_argument("--cells-per-wavelength", type=float, default=None, metavar="N",
                   help="mesh every vessel by the pulse rule: N cells per wavelength of the "
                        "pulse's highest harmonic, so each vessel's dx follows its wave speed "
                        "(the default mesh of vessels without one, N = 30; docs/numerics.md); "
                        "not with --dx")


def add_check_parser(sub) -> None:
    """The `check` subcommand."""
    p = sub.add_parser("check", help="validate a network and print what it holds")
    p.add_argument("network")
    p.add_argument("--dx", type=float, default=None, help="mesh size [m] for every vessel")
    cells_per_wavelength_option(p)
    p.add_argument("-v", "--verbose", action="store_true", help="one line per vessel")
    files_dir_option(p)
    p.set_defaults(func=_check)

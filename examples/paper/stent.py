"""The paper's multiscale case (section 5.3): thoracic aorta, healthy and with a stent.

Runs networks/thoracic_aorta_{healthy,stented}.json (24 cells, 10 cardiac cycles) and
draws, as the paper's figures do: the U/M/D waveforms of Q, u, alpha = A/A0 and p with
the hysteresis loops (p against alpha), and the space-time pictures of the stented case.
Figures go to examples/paper/output/; --json prints the U/M/D pressure summary.

    python examples/paper/stent.py [--cycles 10] [--json]
"""
import argparse
import json
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import vesselnet as vn  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parent / "output"
MMHG = 133.322387415
SITES = {"U": ("proximal", 0.5), "M": (None, 0.5), "D": ("distal", 0.5)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    runs = {}
    for case, mid in (("healthy", "middle"), ("stented", "stent")):
        net = vn.load_network(ROOT / "networks" / f"thoracic_aorta_{case}.json")
        runs[case] = (vn.simulate(net, cycles=args.cycles, snapshots=True,
                                  progress=not args.json), mid)
    qty = [("Q", 1e6, "Q [mL/s]"), ("u", 1.0, "u [m/s]"), ("alpha", 1.0, "alpha = A/A0"),
           ("P", 1 / MMHG, "p [mmHg]")]
    fig, ax = plt.subplots(5, 3, figsize=(12, 15))
    summary = {}
    for j, site in enumerate("UMD"):
        for case, (res, mid) in runs.items():
            vessel = SITES[site][0] or mid
            s = SITES[site][1]
            A0 = 452.39e-6
            t = res.t
            data = {"Q": res.probe(vessel, "Q", s)[1], "u": res.probe(vessel, "u", s)[1],
                    "alpha": res.probe(vessel, "A", s)[1] / A0, "P": res.probe(vessel, "P", s)[1]}
            for i, (key, scale, lab) in enumerate(qty):
                ax[i, j].plot(t, data[key] * scale, label=case)
                ax[i, j].set(ylabel=lab, xlabel="t [s]")
            ax[4, j].plot(data["alpha"], data["P"] / MMHG, label=case)
            ax[4, j].set(xlabel="alpha = A/A0", ylabel="p [mmHg]")
            st = res.stats(vessel, s)
            summary.setdefault(case, {})[site] = {k: round(v, 3) for k, v in st.items()}
        ax[0, j].set_title(f"{site}")
        ax[0, j].legend()
    fig.tight_layout()
    fig.savefig(OUT / "stent_waveforms.png", dpi=110)
    plt.close(fig)
    res, _ = runs["stented"]
    fig, ax = plt.subplots(1, 4, figsize=(16, 4))
    x = np.concatenate([res.snapshots[v]["x"] + k * 0.08 for k, v in
                        enumerate(("proximal", "stent", "distal"))])
    fields = {"Q [mL/s]": ("q", 1e6), "u [m/s]": (None, 1.0), "alpha": ("A", 1 / 452.39e-6),
              "p [mmHg]": ("p", 1 / MMHG)}
    for a, (lab, (key, scale)) in zip(ax, fields.items()):
        if key is None:
            Z = np.concatenate([res.snapshots[v]["q"] / res.snapshots[v]["A"]
                                for v in ("proximal", "stent", "distal")], axis=1)
        else:
            Z = np.concatenate([res.snapshots[v][key] for v in ("proximal", "stent", "distal")],
                               axis=1) * scale
        im = a.pcolormesh(x * 100, res.t, Z, shading="nearest")
        for xc in (4, 12, 20):
            a.axvline(xc, color="w", lw=0.8)
        fig.colorbar(im, ax=a)
        a.set(xlabel="x [cm]", ylabel="t [s]", title=lab)
    fig.tight_layout()
    fig.savefig(OUT / "stent_spacetime.png", dpi=110)
    plt.close(fig)
    if args.json:
        print(json.dumps(summary))
    else:
        for case, sites in summary.items():
            for site, st in sites.items():
                print(f"{case:8s} {site}: P {st['P_sys_mmHg']:.1f}/{st['P_dia_mmHg']:.1f} mmHg, "
                      f"mean {st['P_mean_mmHg']:.1f}")
        print(f"figures in {OUT}/")


if __name__ == "__main__":
    main()

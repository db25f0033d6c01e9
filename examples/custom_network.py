"""Build a network in Python: an aortic-bifurcation-like Y with a viscoelastic wall.

    python examples/custom_network.py

Shows the builder (Network.add_*), a networkx graph as the alternative, a run until
periodic, reading probes, and saving results (CSV + NPZ) to examples/output/custom/.
"""
from pathlib import Path

import networkx as nx
import numpy as np

import vesselnet as vn

MMHG = 133.322387415
T = 1.0
t = np.linspace(0.0, T, 101)[:-1]
q = np.where(t < 0.3, 450e-6 * np.sin(np.pi * t / 0.3), 0.0)       # m^3/s, systole 0.3 s

# 1) the builder
net = vn.Network("custom_Y", rho=1060.0, mu=4e-3)
sls = {"law": "sls", "E0": 6.0e5, "Einf": 4.0e5, "tau_r": 0.01}       # Pa, Pa, s
net.add_vessel("aorta", "heart", "bif", length=0.3, radius=0.012, radius_distal=0.010,
               thickness=1.2e-3, wall=sls, dx=0.01)
for side in ("left", "right"):
    net.add_vessel(f"iliac_{side}", "bif", f"out_{side}", length=0.2, radius=0.006,
                   thickness=0.8e-3, wall=sls, dx=0.01)
    net.add_outlet(f"out_{side}", "rcr", R1=2.0e7, R2=2.0e8, C=5e-9)   # Pa s/m^3, m^3/Pa
net.add_inlet("heart", period=T, t=t, q=q)
net.add_probe("aorta", 0.5, "mid-aorta")
net.add_probe("iliac_left", 0.5, "iliac")

# 2) the same from a networkx graph (edges carry the vessel fields)
G = nx.MultiDiGraph()
G.add_edge("heart", "bif", id="aorta", length=0.3, radius=0.012, radius_distal=0.010,
           thickness=1.2e-3, wall=sls, dx=0.01)
for side in ("left", "right"):
    G.add_edge("bif", f"out_{side}", id=f"iliac_{side}", length=0.2, radius=0.006,
               thickness=0.8e-3, wall=sls, dx=0.01)
same = vn.Network.from_graph(G, inlets=net.data["inlets"], outlets=net.data["outlets"],
                             name="custom_Y", rho=1060.0, mu=4e-3, probes=net.data["probes"])
assert same.summary() == net.summary()

res = vn.simulate(net, cycles=15, until_periodic=True, tol_mmHg=0.5, progress=True)
print(f"{res.summary['cycles']} cycles, last change {res.summary['change_mmHg'][-1]:.3f} mmHg, "
      f"{res.summary['wall_s_per_cycle']:.2f} s per cycle")
for name, (vessel, s) in {"mid-aorta": ("aorta", 0.5), "iliac": ("iliac_left", 0.5)}.items():
    st = res.stats(vessel, s)
    print(f"{name:10s} P {st['P_sys_mmHg']:.1f}/{st['P_dia_mmHg']:.1f} mmHg, "
          f"mean flow {st['Q_mean_mLs']:.1f} mL/s")
out = res.save(Path(__file__).resolve().parent / "output" / "custom")
print(f"results in {out}")

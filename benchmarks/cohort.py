"""Cohort throughput: member-cycles per second of one sweep in-process (SIMD lanes, the
default threads), on a Dask LocalCluster of this machine (2 worker processes x 1 thread)
and on one Dask worker, side by side and alternating; memory per worker; and the time of
a Pulse Wave Database-size cohort (4,374 subjects x 10 beats) extrapolated from the
116-artery network's rate.

    python benchmarks/cohort.py [--members 256] [--rounds 2] [--json]

Each figure is the wall time of the whole sweep call (cluster start excluded, task
scheduling, kernel loads from Taichi's cache and result transfer included).
"""
import argparse
import json
import os
import resource
import time

import numpy as np

PWDB_SUBJECTS, PWDB_BEATS = 4374, 10


def variants(n, seed=14):
    rng = np.random.default_rng(seed)
    return [{"name": f"v{k}", "stiffness": float(rng.uniform(0.8, 1.2)),
             "R": float(rng.uniform(0.8, 1.2))} for k in range(n)]


def rate_in_process(net, var, cycles, dx):
    import vesselnet as vn
    t0 = time.perf_counter()
    vn.simulate_ensemble(net, var, cycles=cycles, dx=dx)
    return len(var) * cycles / (time.perf_counter() - t0)


def rate_dask(client, net, var, cycles, dx, out):
    from vesselnet.run.cohort import sweep
    t0 = time.perf_counter()
    sweep(net, var, out, client=client, cycles=cycles, dx=dx)
    return len(var) * cycles / (time.perf_counter() - t0)


def worker_mem_mb(client):
    return sorted(client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024).values())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=256)
    ap.add_argument("--cycles", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    import tempfile

    import vesselnet as vn
    from vesselnet.run.cohort import close_client, make_client
    net = vn.load_network("boileau_b4_aortic_bifurcation")
    var = variants(a.members)
    dx = 0.02
    res = {"case": f"B4 at dx = {dx} m, {a.members} members, {a.cycles} cycles",
           "in_process": [], "local_cluster_2x1": [], "one_worker": []}
    rate_in_process(net, var[:8], 1, dx)                      # kernels loaded once
    c2 = make_client(workers=2)
    c1 = make_client(workers=1, threads_per_worker=1)
    from vesselnet.run.cohort import warm_workers
    res["warm_s"] = {"2x1": list(warm_workers(c2, net, dx).values()),
                     "1x1": list(warm_workers(c1, net, dx).values())}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.rounds):
            res["in_process"].append(rate_in_process(net, var, a.cycles, dx))
            res["local_cluster_2x1"].append(rate_dask(c2, net, var, a.cycles, dx, f"{tmp}/a{r}"))
            res["one_worker"].append(rate_dask(c1, net, var, a.cycles, dx, f"{tmp}/b{r}"))
        res["worker_peak_mem_mb"] = worker_mem_mb(c2)
        # the 116-artery network (dx = 1 cm): its rate in-process and on the cluster
        pw = vn.load_network("pwdb116")
        pv = variants(16, seed=15)
        res["pwdb116_in_process"] = rate_in_process(pw, pv, 1, 0.01)
        res["pwdb116_local_cluster_2x1"] = rate_dask(c2, pw, pv, 1, 0.01, f"{tmp}/pw")
    for c in (c1, c2):
        close_client(c)
    res["ratio_cluster_over_in_process"] = [b / a_ for a_, b in zip(res["in_process"], res["local_cluster_2x1"])]
    rate = max(res["pwdb116_in_process"], res["pwdb116_local_cluster_2x1"])
    mc = PWDB_SUBJECTS * PWDB_BEATS
    res["pwdb_cohort"] = {
        "member_cycles": mc, "rate_this_machine": rate,
        "hours_this_machine": mc / rate / 3600,
        "hours_16_nodes_x_32_cores": mc / (rate * 16 * 32 / os.cpu_count()) / 3600,
        "arithmetic": f"{PWDB_SUBJECTS} x {PWDB_BEATS} = {mc} member-cycles at {rate:.3g}/s on "
                      f"{os.cpu_count()} cores; a cluster of 16 x 32 cores runs 16 x 32 / "
                      f"{os.cpu_count()} = {16 * 32 // os.cpu_count()} times as many at once "
                      f"(independent tasks, no communication)"}
    print(json.dumps(res, indent=1) if a.json else json.dumps(res, indent=1))


if __name__ == "__main__":
    main()

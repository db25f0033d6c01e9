"""How far apart the host runs two CPUs: the round trip of a cache line between two threads.

On the 2-vCPU virtual machines of the CI kind the host places the two vCPUs close together
(a round trip of about 0.1 us) or far apart (about 0.4-0.5 us) for seconds to minutes at a
time, whatever the guest does; two fused workers lose up to a third of their gain in the
far state (docs/performance.md, section Two workers on a virtual machine).  Benchmarks that
time two workers record this probe next to each timing, so that their numbers can be
compared within one state.

    round_trip_us()  ->  microseconds per round trip, or None if two threads did not run at once

Needs Taichi initialised on the CPU with at least two threads (one ti.init per process:
the caller's).  Each of two threads of one top-level loop increments a shared counter in
turn, waiting for the other's increment between its own; atomic reads keep the compiler
from hoisting the load out of the wait loop.
"""
import time

import taichi as ti

CHUNK = 512          # iterations per CPU thread's chunk of a top-level loop (as vesselnet's workers)
MAX_SPINS = 1 << 22  # polls a thread waits for the other before it gives up (no hang)


@ti.kernel
def _ping_pong(count: ti.types.ndarray(), status: ti.types.ndarray(), rounds: ti.i32):
    for wi in range(2 * CHUNK):
        if wi % CHUNK == 0:
            me = wi // CHUNK                     # thread 0 increments even counts, 1 odd ones
            r = 0
            while r < rounds and status[0] == 0:
                spins = 0
                while ti.atomic_add(count[0], 0) != 2 * r + me and spins < MAX_SPINS:
                    spins += 1
                if spins >= MAX_SPINS:
                    status[0] = 1
                else:
                    ti.atomic_add(count[0], 1)
                r += 1


_ARRAYS = {}


def round_trip_us(rounds: int = 20000):
    """Microseconds per round trip of a cache line between two CPU threads (the median of
    three tries), or None if the two threads did not run at the same time."""
    if not _ARRAYS:
        _ARRAYS["count"] = ti.ndarray(ti.i32, 16)
        _ARRAYS["status"] = ti.ndarray(ti.i32, 16)
    count, status = _ARRAYS["count"], _ARRAYS["status"]
    times = []
    for _ in range(3):
        count.fill(0)
        status.fill(0)
        t0 = time.perf_counter()
        _ping_pong(count, status, rounds)
        dt = time.perf_counter() - t0
        if status.to_numpy()[0] != 0:
            return None
        times.append(dt / rounds * 1e6)
    return sorted(times)[1]


if __name__ == "__main__":
    ti.init(arch=ti.cpu)
    round_trip_us(100)
    for _ in range(10):
        print(f"{round_trip_us():.3f} us per round trip", flush=True)
        time.sleep(0.5)

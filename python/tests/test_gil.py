"""Long computations release the GIL: Python code runs in another thread meanwhile."""

import threading
import time

import nhpid
from conftest import spec


def ticks_during(work):
    """How many iterations of a pure-Python loop ran while `work` ran in another thread."""
    span = {}

    def target():
        span["start"] = time.perf_counter()
        work()
        span["end"] = time.perf_counter()

    stamps = []
    worker = threading.Thread(target=target)
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
        sum(range(100))
    worker.join()
    return sum(span["start"] < t < span["end"] for t in stamps)


def test_sweep_and_simulate_release_the_gil():
    s = nhpid.load(spec("unicycle.nhpid"))
    # With the GIL held for the whole call, no iteration could fall inside it.
    # Calls of a few hundred milliseconds even with the JIT's speed, so that a loaded machine
    # still schedules the loop while they run.
    assert ticks_during(lambda: s.sweep(256, t_end=50, threads=1)) > 100
    assert ticks_during(lambda: s.simulate(t_end=3000, rtol=1e-13)) > 100

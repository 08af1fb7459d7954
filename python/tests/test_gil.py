"""Batched rollouts release the GIL: another Python thread runs while one is in progress."""

import threading
import time

import numpy as np


def test_rollout_batch_releases_the_gil(swing):
    styles = np.tile(swing.styles, (65536 // swing.styles.shape[0] + 1, 1))[:65536]
    s = swing.demo_setup(swing.nominal)
    ticks, stop = [], threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.0005)

    th = threading.Thread(target=tick)
    th.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    fin = swing.rollout_batch(styles, duration=s["duration"], dt=s["duration"] / 4000, final_only=True)
    t1 = time.perf_counter()
    stop.set()
    th.join()
    assert fin.shape == (65536, swing.dofs)
    inside = [t for t in ticks if t0 + 0.1 * (t1 - t0) < t < t1 - 0.1 * (t1 - t0)]
    # with the GIL held the ticking thread could not run at all during the call
    assert len(inside) >= 3, (t1 - t0, len(ticks))

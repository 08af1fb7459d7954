#!/usr/bin/env python3
"""Vectorised numpy baseline for workload W1 (see BENCHMARKS.md).

The same integrator as sdmp's batch path (ARCHITECTURE.md: exact discretisation with
first-order hold, phase table shared by the batch): 4 DoF, J = 3, 30 kernels,
1000 steps, a batch of 65 536 styles, keeping only the final state. Rollouts are laid
along numpy's vector axis; the time loop is in Python (1000 iterations of whole-array
operations), which is how one vectorises a DMP batch in numpy.

    python3 benches/numpy_w1.py [--rollouts N] [--steps T]
"""
import argparse
import time

import numpy as np


def expm(a):
    """Matrix exponential by scaling and squaring of a Taylor series (small matrices)."""
    n = np.linalg.norm(a, 1)
    s = max(0, int(np.ceil(np.log2(n))) + 1) if n > 0 else 0
    a = a / 2**s
    e = np.eye(a.shape[0])
    term = np.eye(a.shape[0])
    for k in range(1, 20):
        term = term @ a / k
        e = e + term
    for _ in range(s):
        e = e @ e
    return e


def coeffs(alpha_z, beta_z, tau, dt):
    a = np.array([[0.0, 1.0], [-alpha_z * beta_z, -alpha_z]]) / tau
    b = np.array([1.0 / tau, 0.0])
    m = np.zeros((4, 4))
    m[:2, :2] = a * dt
    m[:2, 2] = b * dt
    m[2, 3] = 1.0
    e = expm(m)
    phi, g0, g1 = e[:2, :2], e[:2, 2], e[:2, 3]
    return phi, g0 - g1, g1


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--rollouts", type=int, default=65536)
    p.add_argument("--steps", type=int, default=1000)
    args = p.parse_args()
    n, steps, dofs, styles, kernels = args.rollouts, args.steps, 4, 3, 30
    rng = np.random.default_rng(1)
    alpha_z, beta_z, alpha_x, tau, dt = 25.0, 6.25, 3.0, 1.0, 1.0 / steps
    c = np.exp(-alpha_x * np.linspace(0, 1, kernels))
    h = 1.0 / np.diff(c, append=c[-1] * 0.5) ** 2
    w = rng.normal(size=(dofs, styles, kernels)) * 50
    x = np.exp(-alpha_x * np.arange(steps + 1) * dt / tau)
    psi = np.exp(-h[None, :] * (x[:, None] - c[None, :]) ** 2)
    table = (np.einsum("ki,dji->kdj", psi, w) / psi.sum(1)[:, None, None] * x[:, None, None]).astype(np.float32)
    phi, a, b = coeffs(alpha_z, beta_z, tau, dt)
    phi, a, b = phi.astype(np.float32), a.astype(np.float32), b.astype(np.float32)
    s = rng.normal(size=(n, styles)).astype(np.float32)
    g = np.zeros((dofs, 1), np.float32)
    e = np.ones((dofs, n), np.float32)
    z = np.zeros((dofs, n), np.float32)
    t0 = time.perf_counter()
    st = s.T.copy()
    f = np.einsum("dj,jn->dn", table[0], st)
    for k in range(steps):
        fn = np.einsum("dj,jn->dn", table[k + 1], st)
        e, z = (phi[0, 0] * e + phi[0, 1] * z + a[0] * f + a[1] * fn,
                phi[1, 0] * e + phi[1, 1] * z + b[0] * f + b[1] * fn)
        f = fn
    y = g + e
    elapsed = time.perf_counter() - t0
    assert np.isfinite(y).all()
    print(f"numpy W1: {n} rollouts x {steps} steps in {elapsed:.3f} s: "
          f"{n / elapsed:.3e} rollouts/s, {n * steps / elapsed:.3e} rollout-steps/s")


if __name__ == "__main__":
    main()

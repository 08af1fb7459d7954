"""Batched final-state rollouts from Python against the Rust batch throughput (W1).

Workload W1 of `sdmp-sweep bench` (`src/engine/workload.rs`): the model learned from
examples/demos/swing, the nominal demonstration's start, goal, duration and tau,
T = 1000 steps, N = 65536 styles of the bench's R_J low-discrepancy cover of
[-amp, amp]^J (amp = 1.5 max |s_demo|), integration only, final state kept. Python:
`model.rollout_batch(styles, final_only=True)`, a warm-up then `--repeat` timed calls.
Rust: `sdmp-sweep bench --backend cpu --workload joint` on the same machine, which
reports the fastest of its repeats, so both the median and the fastest of the Python
calls are printed. Both run the same lane integrator on rayon's global pool (the Rust
figure also takes the goal error per rollout; the Python one copies the final states
into the numpy array). The best rollout (smallest max_d |y_d(T) - g_d|) must agree.

    python python/bench/batch.py [--rollouts 65536] [--steps 1000] [--repeat 5]
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import sdmp

ROOT = pathlib.Path(__file__).resolve().parents[2]


def bench_styles(n, j, amp):
    """`sdmp::engine::workload::styles(n, j, amp)`: the R_j sequence, f64 then f32."""
    phi = 2.0
    for _ in range(64):
        phi = (1.0 + phi) ** (1.0 / (j + 1.0))
    alpha = np.array([(1.0 / phi ** k) % 1.0 for k in range(1, j + 1)])
    i = np.arange(1, n + 1, dtype=np.float64)[:, None]
    u = (0.5 + alpha[None, :] * i) % 1.0
    return ((2.0 * u - 1.0) * float(np.float32(amp))).astype(np.float32)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rollouts", type=int, default=65536)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cli", default=str(ROOT / "target" / "release" / "sdmp-sweep"))
    a = ap.parse_args()

    model = sdmp.learn(sdmp.load_demos(ROOT / "examples" / "demos" / "swing"))
    s = model.demo_setup(model.nominal)
    amp = np.float32(1.5 * np.abs(model.styles).max())
    styles = bench_styles(a.rollouts, model.n_styles, amp)
    kw = dict(start=s["start"], goal=s["goal"], duration=s["duration"], tau=s["tau"],
              dt=s["duration"] / a.steps, final_only=True)

    fin = model.rollout_batch(styles, **kw)  # warm-up
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        fin = model.rollout_batch(styles, **kw)
        times.append(time.perf_counter() - t0)
    med, best = statistics.median(times), min(times)
    err = np.abs(fin - np.asarray(s["goal"], dtype=np.float32)).max(axis=1)
    py_best = int(np.argmin(err))

    with tempfile.TemporaryDirectory() as d:
        out = pathlib.Path(d) / "bench.json"
        subprocess.run([a.cli, "bench", "--backend", "cpu", "--workload", "joint",
                        "--rollouts", str(a.rollouts), "--steps", str(a.steps),
                        "--repeat", str(a.repeat), "--json", str(out)],
                       cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        rec = json.loads(out.read_text())
    rec = rec[0] if isinstance(rec, list) else rec
    rust = rec["seconds"]

    n = a.rollouts
    print(f"W1: N = {n}, T = {a.steps} steps, D = {model.dofs}, J = {model.n_styles}")
    print(f"python rollout_batch(final_only=True): median {med:.4f} s ({n / med:,.0f} rollouts/s), "
          f"fastest {best:.4f} s ({n / best:,.0f} rollouts/s) of {a.repeat}")
    print(f"rust   sdmp-sweep bench --backend cpu --workload joint: fastest {rust:.4f} s "
          f"({n / rust:,.0f} rollouts/s) of {a.repeat}")
    print(f"python / rust throughput: fastest {rust / best:.3f}, median-vs-fastest {rust / med:.3f}")
    print(f"best rollout: python {py_best}, rust {rec['best_rollout']}")
    if rec["best_rollout"] != py_best:
        print("MISMATCH: the two paths disagree on the best rollout", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

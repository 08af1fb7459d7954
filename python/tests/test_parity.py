"""Parity with the CLI: the same model, the same best style with the same seed."""

import json

import numpy as np
import pytest

import sdmp
from conftest import ROOT, run_cli


def cli_sweep(tmp_path, target, *extra):
    out = tmp_path / "result.json"
    run_cli("--target", target, "--backend", "cpu", "--quiet", "--out", out, *extra)
    return json.loads(out.read_text())


def test_learn_matches_cli_model(tmp_path, swing):
    out = tmp_path / "swing.json"
    run_cli("learn", "--demos", ROOT / "examples/demos/swing", "--out", out)
    cli = sdmp.Model.load(out)
    assert cli.dof_names == swing.dof_names
    assert cli.styles.shape == swing.styles.shape == (15, 3)
    np.testing.assert_allclose(swing.styles, cli.styles, rtol=0, atol=1e-12)
    np.testing.assert_allclose(swing.singular_values, cli.singular_values, rtol=1e-12, atol=0)


@pytest.mark.parametrize(
    "target,set_,seed",
    [("examples/ball.json", "swing", 1), ("examples/ball.json", "swing", 7), ("examples/obstacle.json", "reach", 3)],
)
def test_sweep_best_style_matches_cli(tmp_path, request, target, set_, seed):
    model = request.getfixturevalue(set_)
    cli = cli_sweep(tmp_path, ROOT / target, "--seed", seed)
    py = sdmp.sweep(model, sdmp.Arm.builtin(), ROOT / target, backend="cpu", seed=seed)
    np.testing.assert_allclose(py["best"]["style"], cli["best"]["style"], rtol=0, atol=1e-9)
    assert py["met"] == cli["met"]
    assert py["best"]["stage"] == cli["best"]["stage"]
    assert py["situation"] == cli["situation"]
    assert py["setup"] == cli["setup"]
    # the measures of the best style, as in result.json
    for k, v in cli["best"]["measures"].items():
        if isinstance(v, float):
            assert py["best"]["measures"][k] == pytest.approx(v, rel=1e-9, abs=1e-12), k
        else:
            assert py["best"]["measures"][k] == v, k


def test_sweep_dict_target_and_samples(tmp_path, swing):
    target = json.loads((ROOT / "examples/ball.json").read_text())
    cli = cli_sweep(tmp_path, ROOT / "examples/ball.json", "--seed", 5, "--samples", 4096)
    py = sdmp.sweep(swing, sdmp.Arm.builtin(), target, backend="cpu", samples=4096, seed=5)
    np.testing.assert_allclose(py["best"]["style"], cli["best"]["style"], rtol=0, atol=1e-9)
    # the cover scores the 15 demonstrations' own styles with its 4096 samples (a warm start)
    assert py["stages"][0]["rollouts"] == cli["stages"][0]["rollouts"] == 4096 + 15
    # the best motion comes back as arrays, consistent with the reported miss
    tr = py["best"]["trajectory"]
    t, q, qd, tip = tr["t"], tr["q"], tr["qd"], tr["tip"]
    assert q.shape == qd.shape == (t.size, 4) and tip.shape == (t.size, 3)
    miss = np.linalg.norm(tip - np.asarray(target["ball"]["position"]), axis=1).min()
    assert miss == pytest.approx(py["best"]["measures"]["miss_distance"], rel=1e-6, abs=1e-9)
    tip2, _ = sdmp.Arm.builtin().fk(q)
    np.testing.assert_allclose(tip2, tip, rtol=0, atol=1e-12)


def test_rollout_matches_cli_rollout(tmp_path, swing):
    model_path = tmp_path / "swing.json"
    swing.save(model_path)
    csv = tmp_path / "demo3.csv"
    run_cli("rollout", "--model", model_path, "--demo", 3, "--out", csv)
    cols = csv.read_text().splitlines()[0].split(",")
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    s = swing.demo_setup(2)
    r = swing.rollout(s["style"], start=s["start"], goal=s["goal"], duration=s["duration"], tau=s["tau"], dt=s["dt"])
    names = swing.dof_names
    q_cli = data[:, [cols.index(n) for n in names]]
    qd_cli = data[:, [cols.index(n + "_dot") for n in names]]
    qdd_cli = data[:, [cols.index(n + "_ddot") for n in names]]
    # the CSV is printed with a finite number of digits
    np.testing.assert_allclose(r.t, data[:, cols.index("t")], rtol=0, atol=1e-6)
    np.testing.assert_allclose(r.q, q_cli, rtol=0, atol=1e-6)
    np.testing.assert_allclose(r.qd, qd_cli, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(r.qdd, qdd_cli, rtol=1e-6, atol=1e-5)


def test_rollout_batch_final_states_and_trajectories(swing):
    styles = np.vstack([swing.styles, 0.5 * swing.styles[:3]])
    full = swing.rollout_batch(styles)
    fin = swing.rollout_batch(styles, final_only=True)
    assert full.dtype == fin.dtype == np.float32
    assert fin.shape == (styles.shape[0], swing.dofs)
    # the lane integrator and the per-row twin are the same f32 arithmetic, bit for bit
    np.testing.assert_array_equal(fin, full[:, -1, :])
    # and within f32 accuracy of the f64 reference
    for i in (0, 7, styles.shape[0] - 1):
        ref = swing.rollout(styles[i])
        assert full.shape[1] == ref.q.shape[0]
        np.testing.assert_allclose(full[i], ref.q, rtol=0, atol=1e-4)


def test_infer_style_recovers_a_rollout(swing):
    s = swing.styles[4]
    r = swing.rollout(s)
    np.testing.assert_allclose(swing.infer_style(r.t, r.q), s, rtol=0, atol=0.05 * np.abs(s).max())

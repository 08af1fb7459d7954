"""Model JSON round trips between Python and the CLI."""

import json

import numpy as np

import sdmp
from conftest import ROOT, run_cli


def test_cli_model_loads_and_saves_identically(tmp_path):
    cli = tmp_path / "cli.json"
    run_cli("learn", "--demos", ROOT / "examples/demos/reach", "--out", cli, "--styles", 2, "--kernels", 30)
    m = sdmp.Model.load(cli)
    assert m.n_styles == 2
    back = tmp_path / "back.json"
    m.save(back)
    assert json.loads(back.read_text()) == json.loads(cli.read_text())
    assert json.loads(m.to_json()) == json.loads(cli.read_text())


def test_python_model_drives_the_cli(tmp_path, swing):
    p = tmp_path / "py.json"
    swing.save(p)
    out = tmp_path / "result.json"
    run_cli("--target", ROOT / "examples/ball.json", "--model", p, "--backend", "cpu", "--seed", 2, "--quiet", "--out", out)
    cli = json.loads(out.read_text())
    py = sdmp.sweep(sdmp.Model.load(p), sdmp.Arm.builtin(), ROOT / "examples/ball.json", backend="cpu", seed=2)
    np.testing.assert_allclose(py["best"]["style"], cli["best"]["style"], rtol=0, atol=1e-9)


def test_learn_from_arrays_equals_learn_from_files(tmp_path):
    files = sdmp.load_demos(ROOT / "examples/demos/reach")
    folder = ROOT / "examples/demos/reach"
    ts, qs = [], []
    for csv in sorted(folder.glob("*.csv")):
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
        ts.append(data[:, 0])
        qs.append(data[:, 1:])
    names = open(sorted(folder.glob("*.csv"))[0]).readline().strip().split(",")[1:]
    arrays = sdmp.Demos.from_arrays(ts, qs, dof_names=names, names=files.names)
    a, b = sdmp.learn(arrays), sdmp.learn(files)
    np.testing.assert_allclose(a.styles, b.styles, rtol=0, atol=1e-12)
    assert len(arrays) == len(files)

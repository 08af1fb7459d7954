"""sdmp.StyleMap: the CLI's map files, built and queried from Python."""

import json

import numpy as np
import pytest

import sdmp
from conftest import ROOT, run_cli

SWING = ROOT / "examples" / "demos" / "swing"


def region():
    r = json.loads((SWING / "manifest.json").read_text())["hitting_region"]
    return r["min"] + r["max"]


@pytest.fixture(scope="module")
def cli_map(tmp_path_factory):
    out = tmp_path_factory.mktemp("map") / "map.json"
    run_cli("map", "--demos", SWING, "--points", 24, "--out", out, "--quiet")
    return out


def test_build_matches_the_cli(cli_map, swing):
    py = sdmp.StyleMap.build(swing, sdmp.Arm.builtin(), region(), points=24)
    cli = json.loads(cli_map.read_text())
    assert py.n_balls == len(cli["balls"]) == 24
    assert py.n_hits == sum(1 for b in cli["balls"] if b.get("style"))
    mine = json.loads(py_save(py))
    for a, b in zip(mine["balls"], cli["balls"]):
        np.testing.assert_allclose(a["position"], b["position"], rtol=0, atol=1e-12)
        assert (a.get("style") is None) == (b.get("style") is None)
        if b.get("style") is not None:
            np.testing.assert_allclose(a["style"], b["style"], rtol=0, atol=1e-9)


def py_save(m):
    """The map file `m.save` writes, as text."""
    import pathlib
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = pathlib.Path(d) / "m.json"
        m.save(p)
        return p.read_text()


def test_query_matches_the_cli(tmp_path, cli_map):
    out = tmp_path / "result.json"
    run_cli("--target", ROOT / "examples/ball.json", "--map", cli_map, "--quiet", "--out", out)
    cli = json.loads(out.read_text())
    m = sdmp.StyleMap.load(cli_map)
    py = m.query(ROOT / "examples/ball.json")
    assert py["met"] == cli["met"]
    assert py["best"]["stage"] == cli["best"]["stage"]
    np.testing.assert_allclose(py["best"]["style"], cli["best"]["style"], rtol=0, atol=1e-9)
    tr = py["best"]["trajectory"]
    assert tr["q"].shape == (len(tr["t"]), 4)
    # The answer is a real hit: the f64 tip path passes within the ball's radius.
    ball = json.loads((ROOT / "examples/ball.json").read_text())["ball"]
    miss = np.min(np.linalg.norm(tr["tip"] - np.asarray(ball["position"]), axis=1))
    assert py["met"] and miss <= ball["radius"]


def test_saved_map_reads_in_the_cli(tmp_path, swing):
    m = sdmp.StyleMap.build(swing, sdmp.Arm.builtin(), region(), points=8)
    p = tmp_path / "py_map.json"
    m.save(p)
    again = sdmp.StyleMap.load(p)
    assert again.n_balls == 8 and again.n_hits == m.n_hits
    out = tmp_path / "r.json"
    r = run_cli("--target", ROOT / "examples/ball.json", "--map", p, "--quiet", "--out", out)
    assert r.returncode in (0, 2), r.stderr
    assert json.loads(out.read_text())["target"]["ball"]["radius"] > 0


def test_bad_input_raises(tmp_path, swing):
    with pytest.raises(ValueError, match="box"):
        sdmp.StyleMap.build(swing, sdmp.Arm.builtin(), [0, 0, 0, 1, 1], points=4)
    with pytest.raises(ValueError, match="min < max"):
        sdmp.StyleMap.build(swing, sdmp.Arm.builtin(), [0, 0, 0, 0, 1, 1], points=4)
    bad = tmp_path / "model.json"
    swing.save(bad)
    with pytest.raises(ValueError):
        sdmp.StyleMap.load(bad)
    with pytest.raises(OSError):
        sdmp.StyleMap.load(tmp_path / "missing.json")

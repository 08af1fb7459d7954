"""The README's Python example runs as written (matplotlib stubbed when it is not installed)."""

import os
import re
import sys
import types

import numpy as np
import pytest

from conftest import ROOT


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m, "no ```python block in the README's Python section"
    return m.group(1)


def stub_matplotlib(monkeypatch):
    """A stand-in for matplotlib.pyplot that records the calls (when matplotlib is missing)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        return False
    except ImportError:
        pass

    class Anything:
        def __getattr__(self, name):
            return Anything()

        def __call__(self, *a, **k):
            return Anything()

        def __getitem__(self, i):
            return Anything()

    plt = types.ModuleType("matplotlib.pyplot")
    plt.subplots = lambda *a, **k: (Anything(), [Anything(), Anything()])
    mpl = types.ModuleType("matplotlib")
    mpl.pyplot = plt
    monkeypatch.setitem(sys.modules, "matplotlib", mpl)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", plt)
    return True


def test_readme_example_runs(monkeypatch, tmp_path):
    code = readme_example()
    assert 8 <= len([x for x in code.splitlines() if x.strip() and not x.startswith("#")]) <= 12
    stubbed = stub_matplotlib(monkeypatch)
    monkeypatch.chdir(ROOT)
    ns = {}
    exec(compile(code, "README.md (Python example)", "exec"), ns)
    res = ns["res"]
    assert res["met"] is True
    assert res["best"]["measures"]["miss_distance"] < 0.9 * 0.01
    tr = res["best"]["trajectory"]
    assert tr["q"].shape == tr["qd"].shape and tr["q"].shape[1] == 4
    # the motion starts at rest (the acceleration form) and stays smooth
    assert np.abs(tr["qd"][0]).max() < 0.05
    if not stubbed:
        assert (ROOT / "best.png").is_file()
        os.remove(ROOT / "best.png")


def test_readme_style_map_example_runs(monkeypatch, tmp_path):
    """The README's second Python block (the style map) runs after the first one."""
    section = (ROOT / "README.md").read_text().split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) >= 2, "the README's Python section lost its style-map example"
    stub_matplotlib(monkeypatch)
    monkeypatch.chdir(ROOT)
    ns = {}
    exec(compile(blocks[0], "README.md (Python example)", "exec"), ns)
    monkeypatch.chdir(tmp_path)  # the example writes map.json
    exec(compile(blocks[1], "README.md (style-map example)", "exec"), ns)
    hit = ns["hit"]
    assert hit["met"] is True and hit["best"]["stage"] == "map"
    assert (tmp_path / "map.json").is_file()


def test_readme_rhythmic_example_runs(monkeypatch, tmp_path):
    """The README's rhythmic block (the one with `rhythmic=True`) runs as written."""
    section = (ROOT / "README.md").read_text().split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = [b for b in re.findall(r"```python\n(.*?)```", section, re.S) if "rhythmic=True" in b]
    assert len(blocks) == 1, "the README's Python section lost its rhythmic example"
    # its paths are relative to the repository root; the file it writes lands in tmp_path
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    ns = {"sdmp": __import__("sdmp")}
    exec(compile(blocks[0], "README.md (rhythmic example)", "exec"), ns)
    assert ns["period"] == pytest.approx(1.2, abs=2e-3) and ns["phase"] == pytest.approx(0.5, abs=0.02)
    # the style back within 1 % weighted by the singular values (test_rhythmic.py says why)
    g = ns["gait"]
    s3, sv = g.styles[3], g.singular_values[: g.n_styles]
    assert np.linalg.norm(sv * (ns["style"] - s3)) < 0.01 * np.linalg.norm(sv * s3)
    assert ns["walk"].q.shape == (ns["t"].size, 3)
    assert (tmp_path / "gait.json").is_file()

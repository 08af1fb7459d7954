"""Bad input raises ValueError (files that cannot be read: OSError), with the CLI's message."""

import numpy as np
import pytest

import sdmp
from conftest import ROOT, run_cli


def demo(n=50, d=2, shift=0.0):
    t = np.linspace(0.0, 1.0, n)
    q = np.stack([np.sin(t + shift + k) for k in range(d)], axis=1)
    return t, q


def cli_error(*args):
    r = run_cli(*args, check=False)
    assert r.returncode == 1, r.stderr
    line = [x for x in r.stderr.splitlines() if x.startswith("error: ")][-1]
    return line[len("error: "):]


def write_csv(path, t, q):
    names = ",".join(f"q{k + 1}" for k in range(q.shape[1]))
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header="t," + names, comments="")


def test_one_demo_is_too_few_same_message_as_cli(tmp_path):
    folder = tmp_path / "one"
    folder.mkdir()
    t, q = demo()
    write_csv(folder / "a.csv", t, q)
    msg = cli_error("learn", "--demos", folder, "--out", tmp_path / "m.json")
    with pytest.raises(ValueError) as e:
        sdmp.load_demos(folder)
    assert str(e.value) == msg
    with pytest.raises(ValueError, match="at least 2 are needed"):
        sdmp.Demos.from_arrays([t], [q])


def test_nan_same_message_as_cli(tmp_path):
    folder = tmp_path / "nan"
    folder.mkdir()
    t, q = demo()
    write_csv(folder / "a.csv", t, q)
    q2 = q.copy()
    q2[5, 1] = np.nan
    write_csv(folder / "b.csv", t, q2)
    msg = cli_error("learn", "--demos", folder, "--out", tmp_path / "m.json")
    with pytest.raises(ValueError) as e:
        sdmp.load_demos(folder)
    assert str(e.value) == msg
    with pytest.raises(ValueError, match=r'demonstration "demo2".*DoF 2 at sample 6 is not finite'):
        sdmp.Demos.from_arrays([t, t], [q, q2])


def test_wrong_shapes():
    t, q = demo()
    with pytest.raises(ValueError, match="rows"):
        sdmp.Demos.from_arrays([t, t], [q, q[:-1]])
    with pytest.raises(ValueError, match="2 time arrays but 1"):
        sdmp.Demos.from_arrays([t, t], [q])
    with pytest.raises(ValueError, match="DoFs"):
        sdmp.Demos.from_arrays([t, t], [q, q[:, :1]])
    with pytest.raises(ValueError):
        sdmp.Demos.from_arrays([t, t], [q[:, 0], q[:, 0]])  # 1-D positions


def test_model_argument_errors(swing):
    with pytest.raises(ValueError, match="expected 3 values, got 2"):
        swing.rollout([0.1, 0.2])
    with pytest.raises(ValueError, match=r"invalid start: expected 4 values"):
        swing.rollout(swing.styles[0], start=[0.0, 0.0])
    with pytest.raises(ValueError, match="duration"):
        swing.rollout(swing.styles[0], duration=-1.0)
    with pytest.raises(ValueError, match="shape"):
        swing.rollout_batch(np.zeros((8, 2)))
    with pytest.raises(ValueError, match="not finite"):
        swing.rollout_batch(np.full((8, 3), np.nan))
    with pytest.raises(ValueError, match="dimension mismatch"):
        sdmp.Arm.builtin().fk(np.zeros((5, 3)))


def test_learn_argument_errors_same_message_as_cli(tmp_path):
    demos = sdmp.load_demos(ROOT / "examples/demos/swing")
    for kwargs, flags in [
        (dict(styles=0), ["--styles", "0"]),
        (dict(styles=16), ["--styles", "16"]),
        (dict(energy=1.5), ["--energy", "1.5"]),
        (dict(kernels=1), ["--kernels", "1"]),
        (dict(kernels=400), ["--kernels", "400"]),
        (dict(alpha_z=-1.0), ["--alpha-z=-1"]),
    ]:
        msg = cli_error("learn", "--demos", ROOT / "examples/demos/swing", "--out", tmp_path / "m.json", *flags)
        with pytest.raises(ValueError) as e:
            sdmp.learn(demos, **kwargs)
        assert str(e.value) == msg, kwargs
    with pytest.raises(ValueError, match="not one of lwr, ls, gpr"):
        sdmp.learn(demos, regressor="svm")


def test_files(tmp_path, swing):
    missing = tmp_path / "nope.json"
    with pytest.raises(OSError) as e:
        sdmp.Model.load(missing)
    assert str(missing) in str(e.value)
    with pytest.raises(OSError):
        sdmp.load_demos(tmp_path / "no_such_folder")
    with pytest.raises(OSError):
        swing.save(tmp_path / "no_such_folder" / "m.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"format_version": 1')
    msg = cli_error("rollout", "--model", bad, "--demo", 1, "--out", tmp_path / "x.csv")
    with pytest.raises(ValueError) as e:
        sdmp.Model.load(bad)
    assert str(e.value) == msg
    with pytest.raises(OSError):
        sdmp.sweep(swing, sdmp.Arm.builtin(), tmp_path / "no_target.json")
    with pytest.raises(ValueError, match="backend"):
        sdmp.sweep(swing, sdmp.Arm.builtin(), ROOT / "examples/ball.json", backend="tpu")
    with pytest.raises(ValueError):
        sdmp.sweep(swing, sdmp.Arm.builtin(), {"ball": {"radius": 0.01}})

"""Rhythmic models from Python: learning from the gait walks, reproduction, CLI parity of
the model file, the rollout and `style --json`, and the wrong-kind and bad-argument errors."""

import json

import numpy as np
import pytest

import sdmp
from conftest import ROOT, run_cli

GAIT = ROOT / "examples" / "demos" / "gait"


def nums(v):
    """A vector as the CLI's comma list, each value in its round-trip form."""
    return ",".join(repr(float(x)) for x in np.atleast_1d(v))


def cli_error(*args):
    r = run_cli(*args, check=False)
    assert r.returncode == 1, r.stderr
    return [x for x in r.stderr.splitlines() if x.startswith("error: ")][-1][len("error: "):]


def read_csv(path):
    cols = path.read_text().splitlines()[0].split(",")
    return cols, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.fixture(scope="module")
def demos():
    return sdmp.load_demos(GAIT)


@pytest.fixture(scope="module")
def gait(demos):
    return sdmp.learn(demos, rhythmic=True)


@pytest.fixture(scope="module")
def gait_file(gait, tmp_path_factory):
    p = tmp_path_factory.mktemp("gait") / "gait.json"
    gait.save(p)
    return p


def test_learns_a_rhythmic_model_with_its_report(gait, demos):
    assert isinstance(gait, sdmp.RhythmicModel)
    rep = gait.report
    m = len(demos)
    assert m == 24 and len(rep["demos"]) == m
    assert rep["styles"] == gait.n_styles == gait.styles.shape[1] and gait.styles.shape[0] == m
    assert gait.dof_names == ["hip", "knee", "ankle"] and gait.dofs == 3
    np.testing.assert_array_equal(rep["singular_values"], gait.singular_values)
    assert np.all(np.diff(gait.singular_values) <= 0) and gait.singular_values.size == m
    assert [d["name"] for d in rep["demos"]] == gait.demo_names == demos.names
    np.testing.assert_array_equal([d["period"] for d in rep["demos"]], gait.periods)
    np.testing.assert_array_equal([d["phase"] for d in rep["demos"]], gait.phases)
    assert [d["cycles"] for d in rep["demos"]] == gait.cycles
    assert all(c >= 1 for c in gait.cycles)
    assert np.all((gait.phases >= 0) & (gait.phases < 2 * np.pi))
    # the model's period is its nominal walk's, the median of the walks' periods
    assert gait.period == gait.periods[gait.nominal] == np.sort(gait.periods)[(m - 1) // 2]
    assert all(len(d["error"]) == 3 for d in rep["demos"])
    # a model read back has no report, and the same numbers
    back = sdmp.RhythmicModel.from_json(gait.to_json())
    assert back.report is None
    np.testing.assert_array_equal(back.styles, gait.styles)


def test_every_walk_reproduced_within_one_percent_of_each_joints_range(gait, demos):
    """Each walk's own style, period and phase, rolled out on the cycle, against the walk's
    samples over its steady cycles (re-measured here: linear interpolation of the rollout at
    the demo's times, each joint's range from the demo's own samples)."""
    worst = 0.0
    for k, name in enumerate(demos.names):
        s = gait.demo_setup(k)
        r = gait.rollout(s["style"], period=s["period"], cycles=s["cycles"], phase=s["phase"], dt=s["dt"])
        data = np.loadtxt(GAIT / f"{name}.csv", delimiter=",", skiprows=1)
        t0 = data[0, 0] + s["skipped"]
        steady = (data[:, 0] >= t0 - 1e-9) & (data[:, 0] <= t0 + s["cycles"] * s["period"] + 1e-9)
        t, q = data[steady, 0] - t0, data[steady, 1:]
        assert r.t[-1] == pytest.approx(s["cycles"] * s["period"], abs=s["dt"])
        err = []
        for d in range(3):
            y = np.interp(t, r.t, r.q[:, d])
            err.append(np.sqrt(np.mean((y - q[:, d]) ** 2)) / np.ptp(q[:, d]))
        # the library's own figure (its range from the cycle folded onto 200 phase points)
        np.testing.assert_allclose(err, gait.report["demos"][k]["error"], rtol=0.05, atol=1e-5)
        worst = max(worst, max(err))
    assert worst < 0.01, worst


def test_python_and_cli_models_are_the_same_file(gait, gait_file, tmp_path):
    # the CLI's --kernels defaults to the library's for the model's kind (50 periodic)
    cli = tmp_path / "cli.json"
    run_cli("learn", "--demos", GAIT, "--rhythmic", "--out", cli)
    assert json.loads(cli.read_text()) == json.loads(gait_file.read_text()) == json.loads(gait.to_json())
    m = sdmp.RhythmicModel.load(cli)
    np.testing.assert_array_equal(m.styles, gait.styles)
    assert '"kind": "rhythmic"' in gait_file.read_text()


@pytest.mark.parametrize(
    "kw",
    [
        dict(k=3, period=1.2, cycles=4, phase=0.5),
        dict(k=8, period=0.9, cycles=2.5, phase=-1.0, dt=0.004),
        dict(k=0, cycles=2, start="anchor", start_velocity=[0.1, -0.2, 0.3], anchor_shift=0.05),
    ],
)
def test_rollout_matches_cli_rollout(gait, gait_file, tmp_path, kw):
    kw = dict(kw)
    style = gait.styles[kw.pop("k")]
    args, py = ["--style", nums(style)], {}
    for key in ("period", "cycles", "phase", "dt", "start_velocity"):
        if key in kw:
            args += [f"--{key.replace('_', '-')}", nums(kw[key])]
            py[key] = kw[key]
    if kw.get("start") == "anchor":
        args += ["--start", nums(gait.anchor)]
        py["start"] = gait.anchor
    if "anchor_shift" in kw:
        g = gait.anchor + kw["anchor_shift"]
        args += ["--anchor", nums(g)]
        py["anchor"] = g
    csv = tmp_path / "walk.csv"
    run_cli("rollout", "--model", gait_file, *args, "--out", csv)
    cols, data = read_csv(csv)
    r = gait.rollout(style, **py)
    names = gait.dof_names
    col = lambda ns: data[:, [cols.index(n) for n in ns]]  # noqa: E731
    # the CSV holds every number in its shortest round-trip form
    np.testing.assert_allclose(r.t, data[:, cols.index("t")], rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.q, col(names), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.qd, col([n + "_dot" for n in names]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.qdd, col([n + "_ddot" for n in names]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.phase, data[:, cols.index("phase")], rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.period, data[:, cols.index("period")], rtol=0, atol=1e-12)
    t, q, qd, qdd = r
    assert t is not None and q.shape == qd.shape == qdd.shape == (t.size, 3)
    assert r.period[0] == kw.get("period", gait.period)
    # steps = round(cycles P / dt): the end within half a step (exactly half at a tie, 562.5 here)
    dt = r.t[1] - r.t[0]
    assert abs(r.t[-1] - kw["cycles"] * kw.get("period", gait.period)) <= 0.5 * dt * (1 + 1e-9)


def test_infer_style_recovers_style_period_phase_and_matches_cli(gait, gait_file, tmp_path):
    style = gait.styles[3]
    r = gait.rollout(style, period=1.2, cycles=4, phase=0.5)
    s, period, phase = gait.infer_style(r.t, r.q)
    assert s.shape == (gait.n_styles,)
    # measured: period off by 1.4e-10 s, phase by 3.1e-4 rad
    assert period == pytest.approx(1.2, abs=1e-6)
    assert phase == pytest.approx(0.5, abs=2e-3)
    # The style: 3.6 % of its norm off, nearly all of it in style 8 (0.025), whose
    # singular value is 0.3 % of the first: a direction that barely moves the leg, so
    # the fold's interpolation error moves it most. Weighted by the singular values (each
    # style's share of the forcing) the error is 0.08 %, and the motion of the inferred
    # style, period and phase is the walk's within 0.03 % of each joint's range RMS.
    sv = gait.singular_values[: gait.n_styles]
    assert np.linalg.norm(s - style) < 0.05 * np.linalg.norm(style)
    assert np.linalg.norm(sv * (s - style)) < 0.01 * np.linalg.norm(sv * style)
    back = gait.rollout(s, period=period, cycles=4, phase=phase, dt=r.t[1] - r.t[0])
    n = min(back.t.size, r.t.size)
    rms = np.sqrt(np.mean((back.q[:n] - r.q[:n]) ** 2, axis=0)) / np.ptp(r.q, axis=0)
    assert rms.max() < 1e-3, rms
    # the CLI's `style --json` of the same motion (its CSV) gives the same numbers
    csv = tmp_path / "walk.csv"
    run_cli("rollout", "--model", gait_file, "--style", nums(style), "--period", 1.2, "--cycles", 4, "--phase", 0.5, "--out", csv)
    cli = json.loads(run_cli("style", "--model", gait_file, "--motion", csv, "--json").stdout)
    s2, period2, phase2 = gait.infer_style(r.t, r.q)
    np.testing.assert_allclose(s2, cli["style"], rtol=0, atol=1e-12)
    assert period2 == pytest.approx(cli["period"], rel=0, abs=1e-12)
    assert phase2 == pytest.approx(cli["phase"], rel=0, abs=1e-12)


def test_wrong_kind_is_a_clear_exception(gait, gait_file, swing, tmp_path):
    swing_file = tmp_path / "swing.json"
    swing.save(swing_file)
    with pytest.raises(ValueError, match="this is a rhythmic model") as e:
        sdmp.Model.load(gait_file)
    assert str(e.value) == cli_error("eval", "--model", gait_file, "--style", "0,0,0", "--target", ROOT / "examples/ball.json")
    with pytest.raises(ValueError, match="this is a discrete model"):
        sdmp.RhythmicModel.load(swing_file)
    with pytest.raises(ValueError, match="this is a rhythmic model"):
        sdmp.Model.from_json(gait.to_json())
    with pytest.raises(ValueError, match="this is a discrete model"):
        sdmp.RhythmicModel.from_json(swing.to_json())
    with pytest.raises(TypeError, match="RhythmicModel"):
        sdmp.sweep(gait, sdmp.Arm.builtin(), ROOT / "examples/ball.json")


def test_bad_arguments_raise_with_the_libraries_message(gait, gait_file, demos, tmp_path):
    s = gait.styles[0]
    msg = cli_error("rollout", "--model", gait_file, "--style", "1,2", "--out", tmp_path / "x.csv")
    with pytest.raises(ValueError) as e:
        gait.rollout([1.0, 2.0])
    assert str(e.value) == msg
    msg = cli_error("rollout", "--model", gait_file, "--style", nums(s), "--cycles", 0, "--out", tmp_path / "x.csv")
    with pytest.raises(ValueError) as e:
        gait.rollout(s, cycles=0)
    assert str(e.value) == msg
    for kw, what in [
        (dict(period=-1.0), "period"),
        (dict(dt=float("nan")), "dt"),
        (dict(phase=float("inf")), "phase"),
        (dict(start=[0.0, 0.0]), "start"),
        (dict(anchor=[0.0] * 4), "anchor"),
        (dict(start_velocity=[0.0] * 3), "start_velocity"),
    ]:
        with pytest.raises(ValueError, match=what):
            gait.rollout(s, **kw)
    with pytest.raises(ValueError, match="DoFs"):
        gait.infer_style(np.linspace(0, 1, 50), np.zeros((50, 2)))
    with pytest.raises(ValueError, match="rows"):
        gait.infer_style(np.linspace(0, 1, 50), np.zeros((49, 3)))
    msg = cli_error("learn", "--demos", GAIT, "--rhythmic", "--phase-origin", "hip:top", "--out", tmp_path / "m.json")
    with pytest.raises(ValueError) as e:
        sdmp.learn(demos, rhythmic=True, phase_origin="hip:top")
    assert str(e.value) == msg
    with pytest.raises(ValueError, match="is for a discrete model"):
        sdmp.learn(demos, rhythmic=True, form="paper")
    with pytest.raises(ValueError, match="is for a rhythmic model"):
        sdmp.learn(demos, skip_cycles=1)
    with pytest.raises(ValueError, match="not both"):
        sdmp.learn(demos, rhythmic=True, styles=2, energy=0.9)
    with pytest.raises(ValueError, match="--kernels"):
        sdmp.learn(demos, rhythmic=True, kernels=1)


# --- style and period schedules (the CLI's --keyframe, --style-filter, --period-keyframe)

SCHED = dict(phase=0.7, dt=0.005)


def keyframe_args(frames):
    return [a for t, s in frames for a in ("--keyframe", f"{float(t)!r}:{nums(s)}")]


def period_args(frames):
    return [a for t, p in frames for a in ("--period-keyframe", f"{float(t)!r}:{float(p)!r}")]


def peak_qdd(r, check=True):
    """Peak |q''| over all joints; with `check`, the library's accelerations re-measured
    against the central second differences of the positions (measured: within 1.6 % of
    the peak on a smooth walk at dt = 5 ms, their O(dt^2) error, so 3 % is the bound)."""
    peak = np.abs(r.qdd).max()
    if check:
        dt = r.t[1] - r.t[0]
        fd = np.diff(r.q, 2, axis=0) / dt**2
        assert np.abs(fd - r.qdd[1:-1]).max() <= 0.03 * peak
    return peak


def maxima(t, y, half_window):
    """Times of the samples that are the largest within +-half_window s, refined by the
    parabola through them and their two neighbours."""
    w = int(round(half_window / (t[1] - t[0])))
    out = []
    for k in range(w, y.size - w):
        if y[k] == y[k - w : k + w + 1].max():
            a, b, c = y[k - 1], y[k], y[k + 1]
            out.append(t[k] + 0.5 * (a - c) / (a - 2 * b + c) * (t[1] - t[0]))
    return np.array(out)


def test_scheduled_rollout_matches_cli_rollout(gait, gait_file, tmp_path):
    a, b = gait.styles[0], gait.styles[10]
    frames = [(2.0, a), (3.0, b)]
    periods = [(1.5, 1.0), (3.0, 1.5)]
    csv = tmp_path / "sched.csv"
    run_cli(
        "rollout", "--model", gait_file, *keyframe_args(frames), "--style-filter", 0.1,
        *period_args(periods), "--cycles", 6, "--phase", nums(SCHED["phase"]), "--dt", nums(SCHED["dt"]),
        "--out", csv,
    )
    cols, data = read_csv(csv)
    r = gait.rollout(keyframes=frames, style_filter=0.1, period_keyframes=periods, cycles=6, **SCHED)
    names = gait.dof_names
    col = lambda ns: data[:, [cols.index(n) for n in ns]]  # noqa: E731
    assert r.t.size == data.shape[0]
    # the CSV holds every number in its shortest round-trip form, so it is the same f64
    np.testing.assert_allclose(r.t, data[:, cols.index("t")], rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.q, col(names), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.qd, col([n + "_dot" for n in names]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.qdd, col([n + "_ddot" for n in names]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.phase, data[:, cols.index("phase")], rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.period, data[:, cols.index("period")], rtol=0, atol=1e-12)
    # the schedules took effect: the period ramps 1.0 -> 1.5 s, and the motion differs
    # from style a held
    assert r.period[0] == 1.0 and r.period[-1] == 1.5
    held = gait.rollout(a, period_keyframes=periods, cycles=6, **SCHED)
    assert np.abs(held.q - r.q).max() > 1e-2
    # lists, tuples and arrays are the same pairs
    r2 = gait.rollout(
        keyframes=[[2.0, list(a)], (3.0, tuple(b))], style_filter=0.1, period_keyframes=np.array(periods),
        cycles=6, **SCHED,
    )
    np.testing.assert_array_equal(r2.q, r.q)


def test_filtered_style_change_over_one_period_has_no_acceleration_spike(gait):
    # walks 3 and 14, the pair whose instant change is the largest spike; over all 552
    # ordered pairs of the 24 walks the filtered change over one period measured at most
    # 1.016x (the held larger style's peak is the bar's 1.0)
    a, b = gait.styles[2], gait.styles[13]
    kw = dict(period=1.0, cycles=6, **SCHED)
    larger = max(peak_qdd(gait.rollout(a, **kw)), peak_qdd(gait.rollout(b, **kw)))
    filtered = peak_qdd(gait.rollout(keyframes=[(2.0, a), (3.0, b)], style_filter=0.1, **kw))
    # the same change in 10 ms: a spike the second differences only blur (no check)
    instant = peak_qdd(gait.rollout(keyframes=[(2.0, a), (2.01, b)], **kw), check=False)
    instant_filtered = peak_qdd(gait.rollout(keyframes=[(2.0, a), (2.01, b)], style_filter=0.1, **kw))
    print(f"peak |q''| {larger:.2f}: filtered over one period {filtered / larger:.3f}x, "
          f"instant {instant / larger:.3f}x, instant filtered {instant_filtered / larger:.3f}x")
    assert filtered <= 1.2 * larger, (filtered, larger)  # the bar
    # unfiltered the instant change is a spike (measured 5.7x), and the filter alone
    # removes it (measured 1.000x)
    assert instant > 3 * larger, (instant, larger)
    assert instant_filtered <= 1.2 * larger, (instant_filtered, larger)


def test_period_keyframes_change_the_measured_cycle_length(gait):
    dt = SCHED["dt"]
    r = gait.rollout(gait.styles[2], period_keyframes=[(3.0, 1.0), (4.5, 1.5)], cycles=10, **SCHED)
    # each cycle's top of the hip: the largest sample within +-0.45 s (under half of the
    # shortest period, so one per cycle)
    tops = maxima(r.t, r.q[:, 0], 0.45)
    before = np.diff(tops[tops < 3.0])
    after = np.diff(tops[tops > 4.5])
    print("cycle lengths before", before, "after", after)
    assert before.size >= 1 and after.size >= 3
    # measured: within 1e-13 s of 1.0 and 1.5 (the parabola through a peak is exact enough)
    np.testing.assert_allclose(before, 1.0, rtol=0, atol=2 * dt)
    np.testing.assert_allclose(after, 1.5, rtol=0, atol=2 * dt)
    assert r.period[-1] == 1.5


def test_schedule_errors_name_the_argument(gait, gait_file, tmp_path):
    a, b = gait.styles[0], gait.styles[10]
    out = ["--out", tmp_path / "x.csv"]
    for kw, what in [
        (dict(style=a, keyframes=[(0.0, a)]), "both"),
        (dict(), "neither"),
    ]:
        with pytest.raises(ValueError, match=what) as e:
            gait.rollout(**kw)
        assert "style" in str(e.value) and "keyframes" in str(e.value)
    with pytest.raises(ValueError, match="period / period_keyframes") as e:
        gait.rollout(a, period=1.0, period_keyframes=[(0.0, 1.0)])
    # the values: the library's message naming the keyframe, the CLI's word for word
    cases = [
        (dict(keyframes=[(1.0, a), (1.0, b)]), keyframe_args([(1.0, a), (1.0, b)]), "keyframe 1"),
        (dict(keyframes=[(0.0, a), (1.0, b[:2])]), keyframe_args([(0.0, a), (1.0, b[:2])]), "style of keyframe 1"),
        (dict(style=a, period_keyframes=[(0.0, 1.0), (2.0, -1.0)]),
         ["--style", nums(a), *period_args([(0.0, 1.0), (2.0, -1.0)])], "period: keyframe 1"),
        (dict(style=a, period_keyframes=[(0.0, 1.0), (2.0, 0.0)]),
         ["--style", nums(a), *period_args([(0.0, 1.0), (2.0, 0.0)])], "period: keyframe 1"),
        (dict(style=a, period_keyframes=[(2.0, 1.0), (1.0, 1.2)]),
         ["--style", nums(a), *period_args([(2.0, 1.0), (1.0, 1.2)])], "period schedule"),
        (dict(keyframes=[(0.0, a)], style_filter=0.0), [*keyframe_args([(0.0, a)]), "--style-filter", 0], "style filter"),
    ]
    for kw, args, what in cases:
        with pytest.raises(ValueError, match=what) as e:
            gait.rollout(**kw)
        assert str(e.value) == cli_error("rollout", "--model", gait_file, *args, *out)
    # bad shapes name the argument and the item
    for kw, what in [
        (dict(keyframes=5), "keyframes"),
        (dict(keyframes=[(0.0, a, 1.0)]), "keyframes: item 0"),
        (dict(keyframes=[("x", a)]), "keyframes: item 0: the time"),
        (dict(keyframes=[(0.0, a), (1.0, [[0.0]])]), r"keyframes \(item 1's style\)"),
        (dict(style=a, period_keyframes=[(0.0, "slow")]), "period_keyframes: item 0: the period"),
        (dict(style=a, period_keyframes=[1.0]), "period_keyframes: item 0"),
    ]:
        with pytest.raises(ValueError, match=what):
            gait.rollout(**kw)

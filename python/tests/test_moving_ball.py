"""Issue 22: a flying ball given as a dict takes the target file's keys (`trajectory`,
`racket_normal`, ...), reads back from `result["target"]` as given, and a bad one is a
ValueError naming the field, as the CLI's reader says it."""

import json

import pytest

import sdmp

from conftest import ROOT

BALLISTIC = {"time": 0.0, "position": [0.17, -1.81, -0.61524], "velocity": [0.5, 3.5, 3.1202]}
SAMPLES = [[0.0, 0.23, -1.65, -0.5448], [0.1, 0.27, -1.35, -0.28145], [0.2, 0.31, -1.05, -0.1162],
           [0.3, 0.35, -0.75, -0.04905], [0.4, 0.39, -0.45, -0.08]]


def small(swing, target, **kw):
    return sdmp.sweep(swing, sdmp.Arm.builtin(), target, backend="cpu", samples=256, rounds=1, seed=3, **kw)


def test_a_moving_ball_dict_parses_and_reads_back(swing):
    target = {"ball": {"trajectory": BALLISTIC, "radius": 0.015,
                       "racket_normal": [0, -2, 0], "racket_normal_tolerance": 30}}
    r = small(swing, target)
    ball = r["target"]["ball"]
    assert "position" not in ball
    assert ball["trajectory"] == {**BALLISTIC, "gravity": [0.0, 0.0, -9.81]}
    assert ball["racket_normal"] == [0.0, -1.0, 0.0]
    assert ball["racket_normal_tolerance"] == 30.0
    assert ball["racket_axis"] == [0.0, 0.0, 1.0]
    r = small(swing, [{"ball": {"trajectory": {"samples": SAMPLES}, "radius": 0.015}}] * 2)
    assert [x["target"]["ball"]["trajectory"]["samples"] for x in r] == [SAMPLES, SAMPLES]


def test_the_example_files_and_their_dicts_agree(swing):
    for name in ["moving_ball.json", "incoming.json"]:
        text = json.loads((ROOT / "examples" / name).read_text())
        a, b = small(swing, ROOT / "examples" / name), small(swing, text)
        a, b = (a if isinstance(a, list) else [a]), (b if isinstance(b, list) else [b])
        assert [x["target"] for x in a] == [x["target"] for x in b]


def test_bad_moving_balls_name_the_field(swing):
    cases = [
        ({"ball": {"trajectory": {"samples": SAMPLES[:3]}, "radius": 0.015}},
         "ball.trajectory.samples", "at least 4"),
        ({"ball": {"position": [0, 0, 0], "trajectory": BALLISTIC, "radius": 0.015}},
         "ball.trajectory", "not both"),
        ({"ball": {"position": [0, 0, 0], "radius": 0.015, "racket_axis": [1, 0, 0]}},
         "ball.racket_axis", "racket_normal"),
        ({"ball": {"position": [0, 0, 0], "radius": 0.015}, "duration": [0.9, 0.6]},
         "duration", "0 < min <= max"),
    ]
    for target, field, why in cases:
        with pytest.raises(ValueError) as e:
            small(swing, target)
        assert f'field "{field}"' in str(e.value) and why in str(e.value), str(e.value)


def test_the_duration_keyword_takes_a_range(swing):
    ball = {"ball": {"position": [0.3647, -0.4216, -0.2916], "radius": 0.01}}
    small(swing, ball, duration=(0.6, 0.9))
    with pytest.raises(ValueError, match="0 < min <= max"):
        small(swing, ball, duration=(0.9, 0.6))
    with pytest.raises(ValueError, match="not allowed with tau"):
        small(swing, ball, duration=(0.6, 0.9), tau=0.7)
    with pytest.raises(ValueError, match="a number"):
        small(swing, ball, duration="long")

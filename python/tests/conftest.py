"""Shared fixtures: the repository root, the `sdmp-sweep` binary, the built-in models."""

import os
import pathlib
import subprocess

import pytest

import sdmp

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_path() -> pathlib.Path:
    """The release `sdmp-sweep` (SDMP_SWEEP overrides); built by `cargo test --release`."""
    p = pathlib.Path(os.environ.get("SDMP_SWEEP", ROOT / "target" / "release" / "sdmp-sweep"))
    if not p.is_file():
        pytest.fail(f"{p} not found: build it with `cargo build --release` (or set SDMP_SWEEP)")
    return p


def run_cli(*args, check=True, cwd=ROOT):
    """Runs `sdmp-sweep ARGS` in the repository root; returns the CompletedProcess."""
    r = subprocess.run([str(cli_path()), *map(str, args)], cwd=cwd, capture_output=True, text=True)
    if check and r.returncode not in (0, 2):  # 2: a sweep that did not meet its target
        raise AssertionError(f"sdmp-sweep {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stderr}")
    return r


@pytest.fixture(scope="session")
def swing():
    """The model learned from the built-in swings with the defaults."""
    return sdmp.learn(sdmp.load_demos(ROOT / "examples" / "demos" / "swing"))


@pytest.fixture(scope="session")
def reach():
    """The model learned from the built-in reaches with the defaults."""
    return sdmp.learn(sdmp.load_demos(ROOT / "examples" / "demos" / "reach"))

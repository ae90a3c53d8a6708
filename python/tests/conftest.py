"""Fixtures of the fslam Python tests: the CLI they compare against, the shared data, small generated inputs.

Run by CTest (python.pytest, which sets PYTHONPATH, FSLAM_BINARY and FSLAM_SOURCE_DIR) or directly from the
repository root: `~/.cache/fslam/venv/bin/python -m pytest python/tests` (defaults: build/csrc/cli/fslam and the
module imported from the venv, scripts/build.sh's fslam.pth).
"""

import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("FSLAM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
FSLAM_BINARY = pathlib.Path(os.environ.get("FSLAM_BINARY", SOURCE_DIR / "build" / "csrc" / "cli" / "fslam"))
SHARED_DATA = (
    pathlib.Path(os.environ["FSLAM_SHARED_DIR"]) / "data"
    if "FSLAM_SHARED_DIR" in os.environ
    else SOURCE_DIR.parent / "shared" / "data"
)
TRAJECTORIES = SHARED_DATA / "trajectories"

# The small run every SLAM test shares: `fslam synth` at 128x96 with the demo config's thresholds scaled as
# scripts/demo.sh's small runs, on one thread: the CLI and the module then run with the same team, and a tiny
# problem spends no time in OpenMP barriers on a busy machine (2 threads: 9 s instead of 1 s under a parallel build).
SYNTH_ARGS = ["--scenes", "1", "--frames", "30", "--width", "128", "--height", "96", "--seed", "5"]
SLAM_CONFIG = SOURCE_DIR / "configs" / "slam" / "demo.yaml"
SLAM_OVERRIDES = ["input.height=96", "input.width=128", "slam.motion_thresh=0.6", "runtime.threads=1"]


def run_fslam(*args):
    """Runs the fslam program; returns its stdout (raises with its output when it fails)."""
    done = subprocess.run([str(FSLAM_BINARY), *map(str, args)], capture_output=True, text=True)
    if done.returncode != 0:
        command = " ".join(map(str, args))
        raise AssertionError(f"fslam {command} failed ({done.returncode}):\n{done.stdout}{done.stderr}")
    return done.stdout


@pytest.fixture(scope="session")
def fslam_cli():
    if not FSLAM_BINARY.exists():
        pytest.skip(f"{FSLAM_BINARY} not built")
    return run_fslam


@pytest.fixture(scope="session")
def trajectories():
    if not TRAJECTORIES.is_dir():
        pytest.skip(f"shared trajectories not found at {TRAJECTORIES}")
    return TRAJECTORIES


@pytest.fixture(scope="session")
def synth_sequence(tmp_path_factory, fslam_cli):
    """A generated TartanAir-layout sequence with exact depth and poses (the oracle's input)."""
    root = tmp_path_factory.mktemp("synth")
    fslam_cli("synth", "--output", root, *SYNTH_ARGS)
    return next(root.rglob("pose_left.txt")).parent


@pytest.fixture(scope="session")
def checkpoint(tmp_path_factory, fslam_cli, synth_sequence):
    """A training checkpoint of three steps (prior: none; the one-cycle warm-up needs more than one) and its export."""
    root = tmp_path_factory.mktemp("train")
    data_root = synth_sequence.parents[1]
    fslam_cli(
        "train",
        f"train.data_root={data_root}",
        f"train.output={root / 'run'}",
        "train.steps=3",
        "train.pct_start=0.5",
        "train.iterations=1",
        "train.checkpoint_every=3",
        "data.frames=3",
        "data.height=64",
        "data.width=64",
        "data.min_flow=0.5",
        "data.max_flow=40",
        "data.workers=1",
        "runtime.threads=1",
    )
    checkpoint = next((root / "run" / "checkpoints").glob("step_*.pt"))
    fslam_cli("export", "--weights", checkpoint, "--output", root / "model.fslam")
    return checkpoint, root / "model.fslam"

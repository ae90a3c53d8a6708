"""Errors of the library reach Python as fslam.Error (a RuntimeError) carrying its message."""

import numpy as np
import pytest
import torch

import fslam
from conftest import SLAM_CONFIG


def test_error_is_a_runtime_error():
    assert issubclass(fslam.Error, RuntimeError)


def test_missing_trajectory_file_names_it(tmp_path):
    with pytest.raises(fslam.Error, match="nothing.txt"):
        fslam.read_trajectory(tmp_path / "nothing.txt")


def test_bad_trajectory_line_names_file_and_line(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("0 0 0 0 0 0 0 1\n1 0 0 zero 0 0 0 1\n")
    with pytest.raises(fslam.Error, match=r"bad\.txt.*2"):
        fslam.read_trajectory(path, format="tum")


def test_bad_options_are_named(trajectories):
    ref = trajectories / "freiburg1_xyz-groundtruth.txt"
    with pytest.raises(fslam.Error, match="bogus"):
        fslam.evaluate_traj(ref, ref, align="bogus")
    with pytest.raises(fslam.Error, match="ref must be a fslam.Trajectory or a path"):
        fslam.evaluate_traj(42, ref)
    with pytest.raises(fslam.Error, match=r"poses must be \[N, 7\]"):
        fslam.Trajectory(np.zeros(3), np.zeros((3, 6)))


def test_slam_configuration_errors():
    with pytest.raises(fslam.Error, match="must be network, classical or oracle, got 'magic'"):
        fslam.Slam(flow_source="magic")
    with pytest.raises(fslam.Error, match="needs weights"):
        fslam.Slam(flow_source="network")
    with pytest.raises(fslam.Error, match="slam.no_such_key"):
        fslam.Slam(config=SLAM_CONFIG, flow_source="oracle", overrides=["slam.no_such_key=1"])
    with pytest.raises(fslam.Error, match="nowhere.fslam"):
        fslam.Slam(flow_source="network", weights="nowhere.fslam")


def test_slam_input_errors():
    slam = fslam.Slam(flow_source="oracle")
    intrinsics = [64.0, 64.0, 64.0, 48.0]
    with pytest.raises(fslam.Error, match="uint8"):
        slam.track(torch.zeros(3, 96, 128), 0.0, intrinsics)
    with pytest.raises(fslam.Error, match="intrinsics"):
        slam.track(torch.zeros(3, 96, 128, dtype=torch.uint8), 0.0, [1.0, 2.0])
    with pytest.raises(fslam.Error, match="finish\\(\\) before any track"):
        slam.finish()
    with pytest.raises(fslam.Error, match="save\\(\\) before finish"):
        slam.save("unused")
    with pytest.raises(fslam.Error, match="nowhere"):
        fslam.HybridFlowNet.load("nowhere.fslam")

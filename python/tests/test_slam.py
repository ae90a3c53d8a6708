"""fslam.Slam and fslam.read_sequence against `fslam slam` on the same generated sequence and config: the oracle's
outputs are bit-identical (the same library code on the same frames with the same thread count, docs/python.md)."""

import filecmp

import numpy as np
import pytest
import torch

import fslam
from conftest import SLAM_CONFIG, SLAM_OVERRIDES

OUTPUT_FILES = ["trajectory.txt", "keyframes.txt", "cloud.ply", "keyframes/cameras.txt", "tracking.csv"]


def run_module(sequence_dir, flow_source="oracle", weights=None, numpy_images=False, overrides=SLAM_OVERRIDES):
    frames = fslam.read_sequence(
        sequence_dir, config=SLAM_CONFIG, overrides=overrides, load_depth=flow_source == "oracle"
    )
    slam = fslam.Slam(config=SLAM_CONFIG, weights=weights, flow_source=flow_source, overrides=overrides)
    for frame in frames:
        if numpy_images:
            frame["image"] = frame["image"].permute(1, 2, 0).numpy()
        if flow_source != "oracle":
            frame.pop("depth"), frame.pop("pose")
        assert slam.track(**frame)
    return slam, slam.finish()


def assert_same_outputs(cli_dir, module_dir, keyframe_images=True):
    for name in OUTPUT_FILES:
        assert filecmp.cmp(cli_dir / name, module_dir / name, shallow=False), name
    images = sorted(p.name for p in (cli_dir / "keyframes").glob("*.png"))
    assert images == sorted(p.name for p in (module_dir / "keyframes").glob("*.png"))
    for name in images if keyframe_images else []:
        assert filecmp.cmp(cli_dir / "keyframes" / name, module_dir / "keyframes" / name, shallow=False), name
    depths = sorted(p.name for p in (cli_dir / "depth").glob("*.npy"))
    assert depths and depths == sorted(p.name for p in (module_dir / "depth").glob("*.npy"))
    for name in depths:
        assert filecmp.cmp(cli_dir / "depth" / name, module_dir / "depth" / name, shallow=False), name


@pytest.fixture(scope="module")
def oracle_runs(tmp_path_factory, fslam_cli, synth_sequence):
    root = tmp_path_factory.mktemp("oracle")
    fslam_cli(
        "slam",
        "--config",
        SLAM_CONFIG,
        "--dataset",
        "tartanair",
        "--input",
        synth_sequence,
        "--flow-source",
        "oracle",
        "--output",
        root / "cli",
        *SLAM_OVERRIDES,
    )
    slam, result = run_module(synth_sequence)
    written = slam.save(root / "module")
    return root, slam, result, written


def test_oracle_slam_equals_cli(oracle_runs, synth_sequence):
    root, slam, result, written = oracle_runs
    assert_same_outputs(root / "cli", root / "module")
    assert (root / "module" / "config.yaml").read_text() == (root / "cli" / "config.yaml").read_text()
    assert str(root / "module" / "trajectory.txt") in written
    # The file holds stamps to 9 decimals and poses to 17 significant digits: the same doubles (read as written;
    # fslam.read_trajectory would normalise the quaternions, which carry float32 rounding).
    table = np.loadtxt(root / "cli" / "trajectory.txt")
    np.testing.assert_allclose(result.trajectory.timestamps, table[:, 0], rtol=0, atol=5e-10)
    np.testing.assert_array_equal(result.trajectory.poses, table[:, 1:])
    assert len(result) == slam.frames == len(fslam.read_sequence(synth_sequence, SLAM_CONFIG, SLAM_OVERRIDES))


def test_result_arrays(oracle_runs, synth_sequence):
    root, slam, result, _ = oracle_runs
    n, k = len(result), len(result.keyframes)
    assert k >= 2 and slam.keyframes == k and result.complete and not slam.stopped
    assert result.poses.shape == (n, 7) and result.poses.dtype == torch.float64
    assert result.timestamps.shape == (n,) and int(result.is_keyframe.sum()) == k
    assert result.keyframe_poses.shape == (k, 7)
    assert result.keyframe_disps.shape == (k, 12, 16) and result.keyframe_disps.dtype == torch.float32
    assert result.keyframe_intrinsics.shape == (k, 4)
    points, colours = result.point_cloud
    header = (root / "cli" / "cloud.ply").read_bytes().split(b"end_header")[0].decode()
    vertices = int(next(line for line in header.splitlines() if line.startswith("element vertex")).split()[-1])
    assert points.shape == (vertices, 3) and colours.shape == (vertices, 3) and colours.dtype == torch.uint8
    assert result.stats["frames"] == n
    tracking = result.tracking
    assert tracking["frame_index"].shape == (n,) and tracking["motion"].dtype == torch.float64
    assert int((tracking["keyframe"] & ~tracking["removed"]).sum()) == k
    assert int(tracking["removed"].sum()) == result.stats["removed_keyframes"]
    # The oracle on exact ground truth: a small Sim(3) ATE against the sequence's poses.
    truth = fslam.read_trajectory(synth_sequence / "pose_left.txt", format="tartanair")
    truth = fslam.Trajectory(result.trajectory.timestamps, truth.poses)
    assert fslam.evaluate_traj(truth, result.trajectory).rmse < 0.01


def test_keyframe_tensors_are_shared(oracle_runs):
    _, _, result, _ = oracle_runs
    first = result.keyframes[0]
    # The same storage each time it is read (no copy on the way to Python), and writes show in the result.
    assert first.disp.data_ptr() == result.keyframes[0].disp.data_ptr()
    before = result.keyframe_disps[0].clone()
    first.disp.add_(1.0)
    try:
        torch.testing.assert_close(result.keyframe_disps[0], before + 1.0)
    finally:
        first.disp.sub_(1.0)


def test_numpy_images_give_the_same_run(oracle_runs, synth_sequence):
    _, _, result, _ = oracle_runs
    _, again = run_module(synth_sequence, numpy_images=True)
    torch.testing.assert_close(again.poses, result.poses, rtol=0, atol=0)


def test_sequence_frames(synth_sequence):
    frames = fslam.read_sequence(synth_sequence, SLAM_CONFIG, SLAM_OVERRIDES, load_depth=True)
    frame = frames[-1]
    assert (frames.height, frames.width) == (96, 128)
    assert frame["image"].shape == (3, 96, 128) and frame["image"].dtype == torch.uint8
    assert frame["depth"].shape == (96, 128) and frame["pose"].shape == (7,)
    assert frame["intrinsics"].tolist() == pytest.approx([64.0, 64.0, 64.0, 48.0])
    with pytest.raises(IndexError):
        frames[len(frames)]


@pytest.mark.parametrize("extra", [["filler.mode=online"], ["slam.track_stride=2"]])
def test_filler_modes_and_stride_equal_cli(tmp_path, fslam_cli, synth_sequence, extra):
    overrides = SLAM_OVERRIDES + extra
    fslam_cli(
        "slam",
        "--config",
        SLAM_CONFIG,
        "--dataset",
        "tartanair",
        "--input",
        synth_sequence,
        "--flow-source",
        "oracle",
        "--output",
        tmp_path / "cli",
        *overrides,
    )
    slam, result = run_module(synth_sequence, overrides=overrides)
    slam.save(tmp_path / "module")
    # filler.mode online keeps no frame, so the module writes the keyframes' grid colours, not their images.
    assert_same_outputs(tmp_path / "cli", tmp_path / "module", keyframe_images="filler.mode=online" not in extra)
    assert len(result) == 30

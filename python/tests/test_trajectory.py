"""fslam.read_trajectory / write_trajectory / evaluate_traj against evo's Python API, the CLI and the reference
numbers of the shared trajectory pairs (../shared/data/README.md)."""

import copy
import json

import numpy as np
import pytest
from evo.core import metrics, sync
from evo.main_ape import ape
from evo.tools import file_interface

import fslam

# (reference, estimate, reader): the shared pairs with evo's numbers in ../shared/data/README.md.
PAIRS = [
    ("freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-ORB_kf_mono.txt", "tum"),
    ("fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt", "tum"),
    ("freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", "tum"),
    ("KITTI_00_gt.txt", "KITTI_00_ORB.txt", "kitti"),
]


def evo_ape(ref_path, est_path, reader, align, correct_scale):
    """evo's ATE (translation part) of a pair: evo_ape's association and alignment through its Python API."""
    if reader == "kitti":
        ref = file_interface.read_kitti_poses_file(str(ref_path))
        est = file_interface.read_kitti_poses_file(str(est_path))
    else:
        ref = file_interface.read_tum_trajectory_file(str(ref_path))
        est = file_interface.read_tum_trajectory_file(str(est_path))
        ref, est = sync.associate_trajectories(ref, est, max_diff=0.01)
    result = ape(
        copy.deepcopy(ref),
        copy.deepcopy(est),
        metrics.PoseRelation.translation_part,
        align=align,
        correct_scale=correct_scale,
    )
    return result.stats, len(result.np_arrays["error_array"])


@pytest.mark.parametrize("ref_name, est_name, reader", PAIRS)
@pytest.mark.parametrize("align", ["se3", "sim3"])
def test_evaluate_traj_matches_evo(trajectories, ref_name, est_name, reader, align):
    ours = fslam.evaluate_traj(trajectories / ref_name, trajectories / est_name, align=align)
    stats, pairs = evo_ape(
        trajectories / ref_name, trajectories / est_name, reader, align=True, correct_scale=align == "sim3"
    )
    assert ours.pairs == pairs
    # evo and we fit the same Umeyama alignment in float64 with different operation orders: agreement to ~1e-12
    # relative is rounding; 1e-9 leaves room for the SVD's conditioning on the longer pairs.
    for name in ("rmse", "mean", "median", "std", "min", "max", "sse"):
        assert ours.stats[name] == pytest.approx(stats[name], rel=1e-9), name


def test_evaluate_traj_reference_numbers(trajectories):
    ref, est = trajectories / "freiburg1_xyz-groundtruth.txt", trajectories / "freiburg1_xyz-ORB_kf_mono.txt"
    sim3 = fslam.evaluate_traj(ref, est)
    assert (sim3.pairs, sim3.alignment, sim3.association) == (32, "sim3", "evo")
    assert sim3.rmse == pytest.approx(0.009754582, abs=1e-9)
    assert sim3.scale == pytest.approx(1.105622364, abs=1e-9)
    assert (sim3.mean, sim3.median, sim3.std) == pytest.approx((0.008219, 0.007909, 0.005254), abs=1e-6)
    assert fslam.evaluate_traj(ref, est, align="se3").rmse == pytest.approx(0.024301632, abs=1e-9)
    assert sim3.errors.shape == (32,) and sim3.rotation.shape == (3, 3) and sim3.translation.shape == (3,)
    assert np.sqrt(np.mean(sim3.errors**2)) == pytest.approx(sim3.rmse, rel=1e-12)


@pytest.mark.parametrize("align", ["none", "se3", "sim3", "scale"])
def test_evaluate_traj_equals_cli(fslam_cli, trajectories, align):
    ref, est = trajectories / "fr2_desk_groundtruth.txt", trajectories / "fr2_desk_ORB.txt"
    cli = json.loads(fslam_cli("evaluate-traj", ref, est, "--align", align, "--json"))
    ours = fslam.evaluate_traj(fslam.read_trajectory(ref), fslam.read_trajectory(est), align=align)
    # The same library call on the same parsed files: the CLI's JSON (12 significant digits) is our json().
    assert json.loads(ours.json()) == cli
    assert ours.report() == fslam_cli("evaluate-traj", ref, est, "--align", align)


def test_evaluate_traj_options_match_cli(fslam_cli, trajectories):
    ref, est = trajectories / "freiburg1_xyz-groundtruth.txt", trajectories / "freiburg1_xyz-rgbdslam.txt"
    cli = json.loads(
        fslam_cli(
            "evaluate-traj",
            ref,
            est,
            "--assoc",
            "tum",
            "--max-diff",
            "0.02",
            "--offset",
            "0.001",
            "--n-align",
            "100",
            "--json",
        )
    )
    ours = fslam.evaluate_traj(ref, est, assoc="tum", max_diff=0.02, offset=0.001, n_align=100)
    assert json.loads(ours.json()) == cli


@pytest.mark.parametrize("name", ["freiburg1_xyz-rgbdslam.txt", "V102_groundtruth.csv", "KITTI_00_gt.txt"])
def test_read_trajectory_matches_evo(trajectories, name):
    ours = fslam.read_trajectory(trajectories / name)
    if name.endswith(".csv"):
        theirs = file_interface.read_euroc_csv_trajectory(str(trajectories / name))
    elif name.startswith("KITTI"):
        theirs = file_interface.read_kitti_poses_file(str(trajectories / name))
    else:
        theirs = file_interface.read_tum_trajectory_file(str(trajectories / name))
    assert len(ours) == theirs.num_poses and ours.poses.shape == (theirs.num_poses, 7)
    np.testing.assert_allclose(ours.poses[:, :3], theirs.positions_xyz, rtol=0, atol=1e-12)
    # evo's quaternions are w x y z as in the file; ours x y z w (DESIGN.md §3), normalised on reading.
    q = theirs.orientations_quat_wxyz[:, [1, 2, 3, 0]]
    q = q / np.linalg.norm(q, axis=1, keepdims=True) * np.sign(np.sum(q * ours.poses[:, 3:], axis=1, keepdims=True))
    np.testing.assert_allclose(ours.poses[:, 3:], q, rtol=0, atol=1e-12)
    if hasattr(theirs, "timestamps"):
        np.testing.assert_array_equal(ours.timestamps, theirs.timestamps)
    else:
        assert ours.timestamps.shape == (0,)


def test_write_trajectory_round_trip(tmp_path, fslam_cli, trajectories):
    source = fslam.read_trajectory(trajectories / "freiburg1_xyz-ORB_kf_mono.txt")
    rebuilt = fslam.Trajectory(source.timestamps, source.poses)
    fslam.write_trajectory(tmp_path / "copy.txt", rebuilt)
    again = fslam.read_trajectory(tmp_path / "copy.txt", strict=True)
    np.testing.assert_array_equal(again.timestamps, source.timestamps)  # 9-decimal stamps of the file
    np.testing.assert_allclose(again.poses, source.poses, rtol=0, atol=1e-15)
    ref = trajectories / "freiburg1_xyz-groundtruth.txt"
    cli = json.loads(fslam_cli("evaluate-traj", ref, tmp_path / "copy.txt", "--json"))
    assert json.loads(fslam.evaluate_traj(ref, tmp_path / "copy.txt").json()) == cli


@pytest.mark.parametrize("format,atol", [("tum", 1e-15), ("euroc", 1e-15), ("kitti", 1e-15), ("tartanair", 1e-12)])
def test_write_trajectory_in_every_format_reads_back(tmp_path, trajectories, format, atol):
    source = fslam.read_trajectory(trajectories / "freiburg1_xyz-ORB_kf_mono.txt")
    path = tmp_path / ("copy.csv" if format == "euroc" else "copy.txt")
    fslam.write_trajectory(path, source, format=format)
    again = fslam.read_trajectory(path, format=format)
    # Same orientation up to the quaternion's sign, same position.
    np.testing.assert_allclose(again.poses[:, :3], source.poses[:, :3], rtol=0, atol=atol)
    dots = np.abs(np.sum(again.poses[:, 3:] * source.poses[:, 3:], axis=1))
    np.testing.assert_allclose(dots, 1.0, rtol=0, atol=1e-12)
    if format in ("tum", "euroc"):
        np.testing.assert_allclose(again.timestamps, source.timestamps, rtol=0, atol=1e-6)
    with pytest.raises(fslam.Error, match="name the format"):
        fslam.write_trajectory(tmp_path / "auto.txt", source, format="auto")

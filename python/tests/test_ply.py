"""fslam.read_ply / write_ply (base/ply.h) against the files the CLI writes and numpy's own values."""

import numpy as np
import pytest

import fslam

from conftest import run_fslam


def test_round_trip_in_every_encoding(tmp_path):
    rng = np.random.default_rng(3)
    points = rng.normal(size=(100, 3)) * 5
    colours = rng.integers(0, 256, size=(100, 3), dtype=np.uint8)
    for ascii in (False, True):
        fslam.write_ply(tmp_path / "double.ply", points, ascii=ascii, double_precision=True)
        read, none = fslam.read_ply(tmp_path / "double.ply")
        assert none is None
        np.testing.assert_array_equal(read, points)
        fslam.write_ply(tmp_path / "float.ply", points, colours, ascii=ascii)
        read, rgb = fslam.read_ply(tmp_path / "float.ply")
        np.testing.assert_array_equal(read.astype(np.float32), points.astype(np.float32))
        np.testing.assert_array_equal(rgb, colours)


def test_reads_the_reference_cloud_fslam_synth_writes(tmp_path):
    run_fslam("synth", "--output", tmp_path, "--scenes", "1", "--frames", "10", "--width", "64", "--height", "48")
    (cloud,) = tmp_path.glob("**/gt_cloud.ply")
    points, colours = fslam.read_ply(cloud)
    assert colours is None
    # Every 10th frame's exact depth, every 4th pixel: frame 0 alone, 16 x 12 points, all finite.
    assert points.shape == (16 * 12, 3)
    assert np.isfinite(points).all()


def test_bad_input_is_an_error_naming_it(tmp_path):
    with pytest.raises(fslam.Error, match="absent.ply"):
        fslam.read_ply(tmp_path / "absent.ply")
    (tmp_path / "text.ply").write_text("hello\n")
    with pytest.raises(fslam.Error, match="not a PLY file"):
        fslam.read_ply(tmp_path / "text.ply")
    with pytest.raises(fslam.Error, match=r"\[N, 3\]"):
        fslam.write_ply(tmp_path / "flat.ply", np.zeros(6))
    with pytest.raises(fslam.Error, match="uint8"):
        fslam.write_ply(tmp_path / "wide.ply", np.zeros((2, 3)), np.full((2, 3), 300))
    with pytest.raises(fslam.Error, match="vertex 1 is not finite"):
        fslam.write_ply(tmp_path / "nan.ply", np.array([[0.0, 0, 0], [np.nan, 0, 0]]))
    assert not (tmp_path / "nan.ply").exists()

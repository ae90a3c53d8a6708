// Dataset readers for inference and evaluation. Each parses the dataset's lists and calibration, checks them
// (errors name the file and line), and returns a streaming Sequence (fslam/data/sequence.h).
//
// Ground-truth poses are converted to world→camera [tx ty tz qx qy qz qw]; trajectory files of the datasets are
// camera→world.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "fslam/base/dataset_registry.h"
#include "fslam/data/sequence.h"

namespace fslam::data {

// TUM RGB-D: rgb.txt, optional depth.txt, and ground truth, associated to the rgb stamps by nearest stamp within
// options.max_time_diff (frames without a pose inside the tolerance get none). Ground truth is groundtruth.txt
// (TUM format, by stamp), or else truth_cam_poses.txt (one row per rgb.txt line, tab- or space-separated, matched
// by row; its stamps then become the frame timestamps). Intrinsics: calibration.txt ("fx fy cx cy [k1 k2 p1 p2
// [k3]]"), else a yaml with Camera.fx ... Camera.k1 ..., else TUM's published fr1/fr2/fr3 calibration chosen from
// the folder name (freiburg1/2/3 or fr1/2/3; fr1 and fr2 undistorted with their published coefficients).
// Depth PNGs are 16-bit with factor 5000.
std::unique_ptr<Sequence> open_tum(const std::filesystem::path& root, const ReaderOptions& options = {});

// ETH3D SLAM: the TUM layout with calibration.txt (undistorted images); depth factor 5000.
std::unique_ptr<Sequence> open_eth3d(const std::filesystem::path& root, const ReaderOptions& options = {});

// EuRoC MAV: root is the sequence folder holding mav0/ (or mav0 itself). cam0/data.csv (ns stamps), cam0/sensor.yaml
// (pinhole + radial-tangential), undistorted to the same pinhole intrinsics. Ground truth where
// state_groundtruth_estimate0/data.csv exists: body poses (ns, p, q as w x y z) at the nearest stamp within
// options.max_time_diff, converted to cam0 with T_WC = T_WB · T_BS.
std::unique_ptr<Sequence> open_euroc(const std::filesystem::path& root, const ReaderOptions& options = {});

// 7-Scenes: a seq-XX folder of frame-XXXXXX.color.png, .depth.png (mm, 65535 invalid) and .pose.txt (4×4
// camera→world). Intrinsics fx = fy = 585, cx = 320, cy = 240; timestamps index / options.fps.
std::unique_ptr<Sequence> open_7scenes(const std::filesystem::path& seq_dir, const ReaderOptions& options = {});

// TartanAir: image_left/NNNNNN_left.png, depth_left/NNNNNN_left_depth.npy (float32 metres), pose_left.txt
// (camera→world, NED: axes reordered [1, 2, 0, 4, 5, 3, 6] then inverted). fx = fy = 320, cx = 320, cy = 240 at
// TartanAir's 640×480; other image sizes (fslam synth) scale that camera: fx = fy = cx = W/2, cy = H/2.
// Poses and depths are metric (scale 1); the training dataset divides by 5. Timestamps index / options.fps.
std::unique_ptr<Sequence> open_tartanair(const std::filesystem::path& root, const ReaderOptions& options = {});

// ICL-NUIM (the 5-frame layout): color/N.png, depth/N.png (factor 5000), pose.txt (one "tx ty tz qx qy qz qw"
// camera→world row per frame). fx 481.2, fy −480.0, cx 319.5, cy 239.5 (the negative fy is the dataset's).
std::unique_ptr<Sequence> open_icl_nuim(const std::filesystem::path& root, const ReaderOptions& options = {});

// Reads "fx fy cx cy [k1 k2 p1 p2 [k3]]" (whitespace separated, '#' comments) for a camera of the given size.
Camera read_calibration_file(const std::filesystem::path& path, int64_t width, int64_t height);

// A folder of images (.png, .jpg, .jpeg, .bmp, .tif, .tiff; sorted by name) with an intrinsics file as
// read_calibration_file (default: calibration.txt inside the folder). Timestamps: the file stem when every stem is a
// number, else index / options.fps.
std::unique_ptr<Sequence> open_image_folder(const std::filesystem::path& dir,
                                            const std::filesystem::path& calibration = {},
                                            const ReaderOptions& options = {});

// A video file read with cv::VideoCapture, intrinsics as read_calibration_file. Frames are decoded in order; reading
// backwards seeks. Timestamps index / the container's fps (options.fps when it reports none).
std::unique_ptr<Sequence> open_video(const std::filesystem::path& path, const std::filesystem::path& calibration,
                                     const ReaderOptions& options = {});

// The reader of a benchmark dataset (base/dataset_registry.h): open_tum, open_euroc, open_eth3d, open_7scenes or
// open_tartanair.
std::unique_ptr<Sequence> open_dataset(const base::DatasetInfo& dataset, const std::filesystem::path& sequence_dir,
                                       const ReaderOptions& options = {});

// Picks the reader from the layout: a video file; mav0/ (EuRoC); image_left/ + pose_left.txt (TartanAir);
// frame-000000.color.png (7-Scenes); rgb.txt + calibration.txt (ETH3D); rgb.txt (TUM); color/ + pose.txt
// (ICL-NUIM); else an image folder. `calibration` is used by the image folder and video readers.
std::unique_ptr<Sequence> open_sequence(const std::filesystem::path& path, const ReaderOptions& options = {},
                                        const std::filesystem::path& calibration = {});

}  // namespace fslam::data

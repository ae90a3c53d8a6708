// A synthetic scene (fslam/data/synth.h) written in a benchmark's own on-disk layout, so that the readers, the
// dataset configs (configs/slam/tum.yaml, euroc.yaml) and `fslam evaluate --dataset tum|euroc` run on a sequence
// whose ground truth is exact: `fslam synth --layout tum|euroc`.
//
// TUM RGB-D (30 Hz): rgb/<t>.png, depth/<t>.png (uint16, metres × 5000, 0 beyond 13.1 m), rgb.txt and depth.txt
// (`t path`, the same stamps), groundtruth.txt (TUM: camera→world), calibration.txt (`fx fy cx cy`, no distortion),
// and gt_cloud.ply, the reference cloud of `fslam evaluate --map` (SynthReferenceCloud; real TUM has none).
// EuRoC MAV (20 Hz, stamps in ns): mav0/cam0/data.csv, mav0/cam0/data/<ns>.png (8-bit gray), mav0/cam0/sensor.yaml
// (pinhole intrinsics, zero radial-tangential distortion, resolution, T_BS = body_from_cam), and
// mav0/state_groundtruth_estimate0/data.csv: the body's poses T_WB = T_WC · T_BS⁻¹, as the real dataset's.
#pragma once

#include <filesystem>
#include <string>

#include "fslam/base/rigid3.h"
#include "fslam/data/synth.h"

namespace fslam::data {

enum class SynthLayout { kTartanAir, kTum, kEuroc };

// "tartanair" | "tum" | "euroc"; anything else is an error naming the choices.
SynthLayout synth_layout_from_name(const std::string& name);

// EuRoC's cam0 extrinsics (T_BS of V1_01_easy's mav0/cam0/sensor.yaml, projected onto SO(3)): the default body frame
// of write_synth_euroc, so that the body and cam0 ground truths differ as they do on the real sequences.
base::Rigid3d euroc_cam0_body_from_cam();

// Scene `scene_index` in TUM RGB-D's layout under `dir`; returns the camera poses written (cam_from_world).
std::vector<base::Rigid3d> write_synth_tum(const std::filesystem::path& dir, const SynthOptions& options,
                                           int64_t scene_index);

// Scene `scene_index` in EuRoC's layout under `dir` (the sequence folder: dir/mav0/...); returns the camera poses.
std::vector<base::Rigid3d> write_synth_euroc(const std::filesystem::path& dir, const SynthOptions& options,
                                             int64_t scene_index,
                                             const base::Rigid3d& body_from_cam = euroc_cam0_body_from_cam());

// `scenes` scenes under `output`, named as the dataset's evaluation sequences (the registry's folders: TUM
// rgbd_dataset_freiburg1_360, ..., EuRoC MH_01_easy, ...; TartanAir synth_NNN/Easy/P000), so that
// `fslam evaluate --dataset <layout> --root output` finds them. Returns the sequence directories.
std::vector<std::filesystem::path> write_synth_sequences(const std::filesystem::path& output,
                                                         const SynthOptions& options, int64_t scenes,
                                                         SynthLayout layout);

}  // namespace fslam::data

// slam_sequence SEQUENCE OUTPUT_DIR [MODEL]: online SLAM on a dataset sequence or an image folder through the
// fslam::slam library, with SlamOptions' defaults at the sequence's own size (cropped to multiples of 8). With MODEL (a
// training checkpoint or an exported .fslam file) the network gives the flow; without it the oracle does, from the
// sequence's ground-truth poses and depths (e.g. `fslam synth` output). Writes the usual outputs (trajectory.txt,
// keyframes, cloud.ply, stats.json) and prints the Sim(3) ATE when the sequence has ground truth.
#include <exception>
#include <iostream>
#include <memory>

#include "fslam/data/readers.h"
#include "fslam/io/model_file.h"
#include "fslam/slam/network_flow_source.h"
#include "fslam/slam/oracle_flow_source.h"
#include "fslam/slam/slam_run.h"

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::cerr << "usage: slam_sequence SEQUENCE OUTPUT_DIR [MODEL]\n";
    return 2;
  }
  try {
    fslam::data::ReaderOptions reader;
    reader.load_depth = argc == 3;  // the oracle needs the ground-truth depth
    fslam::slam::FrameInput input(fslam::data::open_sequence(argv[1], reader));

    std::shared_ptr<fslam::slam::FlowSource> source;
    if (argc == 4) {
      fslam::io::LoadedModel loaded = fslam::io::load_inference_model(argv[3], c10::Device(c10::kCPU));
      source = std::make_shared<fslam::slam::NetworkFlowSource>(loaded.model, /*half_features=*/false);
    } else {
      source = std::make_shared<fslam::slam::OracleFlowSource>();
    }

    fslam::slam::SlamRunOptions options;
    options.output = argv[2];
    options.plot = true;  // the ATE against the sequence's ground truth, when it has some
    const fslam::slam::SlamRunSummary summary = fslam::slam::run_slam(options, input, source);
    std::cout << "frames " << summary.stats.frames << "\nkeyframes " << summary.stats.keyframes << "\n";
    if (summary.ate_rmse) std::cout << "ate_rmse " << *summary.ate_rmse << "\n";
    return summary.complete ? 0 : 1;
  } catch (const std::exception& error) {
    std::cerr << error.what() << "\n";
    return 1;
  }
}

// The `model:` section of a config: every choice that builds a HybridFlowNet (net/hybrid_flow_net.h), shared by
// `fslam train` (which stores the resolved section in each checkpoint), `fslam export` and the model loader.
//
// The section maps 1:1 onto net::HybridFlowNetOptions through net::hybrid_flow_net_options_table(), plus
// `prior_weights` (the training run's source of the frozen prior's weights; not part of the network's options). Keys a
// stored config lacks take the defaults, so a checkpoint written before a key existed loads with the value it was
// trained with. The keys are the field paths (`ba.steps`); files written when they were flat (`ba_steps`,
// model_renamed_keys()) still load: model_options_from_yaml reads their keys as the current ones.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "fslam/io/config.h"
#include "fslam/net/hybrid_flow_net.h"
#include "fslam/net/options_table.h"
#include "fslam/util/option_table.h"

namespace fslam::io {

extern const char* const kPriorWeightsDoc;
// The flat keys of earlier versions and their field paths (`model.ba_steps` -> `model.ba.steps`).
const std::vector<RenamedKey>& model_renamed_keys();

// Adds the whole section under `model` to a table over a struct holding the network options and the prior's weights.
template <typename Options>
void add_model_section(util::OptionTable<Options>& table, net::HybridFlowNetOptions Options::*network,
                       std::filesystem::path Options::*prior_weights) {
  table.add_table("model", network, net::hybrid_flow_net_options_table())
      .add("model.prior_weights", prior_weights, kPriorWeightsDoc);
}

// The YAML schema and defaults of the `model:` section ("model:\n  prior: none\n  ..."), to be placed at the top
// level of a command's defaults document.
const std::string& model_config_defaults();

// Reads the `model:` section of a resolved config (made with model_config_defaults() in its schema) and checks the
// options. Throws fslam::Error naming the key for a bad value (unknown prior, corr_scale, ba_implementation, or a
// value out of range).
net::HybridFlowNetOptions model_options_from_config(const Config& config);

// The `model:` section of a config YAML text (e.g. a checkpoint's resolved config; other top-level sections are
// ignored), merged onto the defaults and read as above; keys of earlier versions are read as their replacement.
// Unknown or mistyped keys throw fslam::Error naming the key and `origin`; a text without a `model:` section gives
// the defaults.
net::HybridFlowNetOptions model_options_from_yaml(const std::string& yaml_text, const std::string& origin);

// The inverse: the `model:` section (YAML text) that model_options_from_yaml reads back as `options`.
// `prior_weights` is written empty (an exported model carries the prior's weights itself).
std::string model_config_yaml(const net::HybridFlowNetOptions& options);

}  // namespace fslam::io

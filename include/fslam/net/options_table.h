// The option table of net::HybridFlowNetOptions (util/option_table.h): the `model:` section of a config below
// `model.` (io/model_config.h adds prior_weights), with the corr, reliability and BA tables nested.
// HybridFlowNetOptions::check() validates through it.
#pragma once

#include <cstdint>

#include "fslam/net/hybrid_flow_net.h"
#include "fslam/util/option_table.h"

namespace fslam::net {

// Bounded like the correlation (corr/options_table.h): a model file's config is read before any weight.
inline constexpr int64_t kMaxFusionBlocks = 64;

const util::OptionTable<HybridFlowNetOptions>& hybrid_flow_net_options_table();

}  // namespace fslam::net

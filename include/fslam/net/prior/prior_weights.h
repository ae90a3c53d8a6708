// The prior branch's weight file: what tools/convert_foundationstereo.py writes and PriorBranch loads.
//
// Format: a torch.save (zip) archive of a plain dict {str: Tensor} holding the official checkpoint's `feature.*`,
// `cnet.*` (and `cam.*`, `sam.*`) entries under their official names, aliases dropped (only `...norm3.*`, never
// `...downsample.1.*` of cnet), plus the entry "__format__" → kPriorWeightFormat (a str).
#pragma once

#include <ATen/ATen.h>

#include <filesystem>
#include <map>
#include <string>

namespace fslam::net::prior {

class PriorBranch;

inline constexpr const char* kPriorWeightFormat = "fslam.prior.foundationstereo-vits.v1";

// Reads a weight file: name → tensor. Throws fslam::Error naming the file when it is missing, truncated, not a
// torch.save archive, not a dict of tensors, or of another format.
std::map<std::string, at::Tensor> read_prior_weights(const std::filesystem::path& path);

// Copies `weights` into every parameter and buffer of `branch` (cast to the branch's dtype). Entries that share
// storage with an earlier one (the aliases) are filled through it. Throws fslam::Error naming the key for a missing
// entry, a shape mismatch, or an entry the branch does not have (except `cam.*` / `sam.*` when attention is off).
void load_prior_weights(PriorBranch& branch, const std::map<std::string, at::Tensor>& weights);
void load_prior_weights(PriorBranch& branch, const std::filesystem::path& path);

}  // namespace fslam::net::prior

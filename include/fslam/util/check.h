// Error reporting shared by every layer (header-only, no dependencies beyond the standard library).
//
// FSLAM_CHECK is for bad input and API misuse: it throws fslam::Error with a message that names the offending
// argument, key, file or line. Internal invariants use assert().
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace fslam {

// The one exception type fslam throws for bad input; the CLI prints what() and exits nonzero.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
template <typename... Args>
std::string concat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}
}  // namespace detail

}  // namespace fslam

// Throws fslam::Error("<message parts>") when cond is false.
#define FSLAM_CHECK(cond, ...)                                               \
  do {                                                                       \
    if (!(cond)) throw ::fslam::Error(::fslam::detail::concat(__VA_ARGS__)); \
  } while (false)

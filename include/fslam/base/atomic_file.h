// Atomic file writes: a killed process leaves either the old file or the complete new one, never a partial file.
// The temporary file is ".<name>.tmp.<pid>" in the target's directory; one left by a killed process is never taken
// for the file itself (readers look for the final name), and remove_abandoned_temporaries clears it away.
//
// Test hook: FSLAM_TEST_SLOW_WRITE_MS=N (read once per process; unset or 0: no cost but one branch per write) makes
// every write pause N ms while its temporary file exists: after the first chunk of a streamed write (a checkpoint is
// then partly written), after the whole content of the others, always before the flush and the rename. It lets a
// test's SIGKILL land inside a write (tests/cli/cli_test.sh, tools/fault_inject.sh).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace fslam::base {

// Writes `contents` to `path` through a temporary file in the same directory, flushed and then renamed.
void write_file_atomic(const std::filesystem::path& path, const std::string& contents);

// Calls `write(tmp_path)` to produce the file under a temporary name, then renames it onto `path`. Use it for
// writers that need a path (torch::save, cv::imwrite). The temporary file is removed if `write` throws.
void write_atomic_with(const std::filesystem::path& path,
                       const std::function<void(const std::filesystem::path&)>& write);

// Appends `size` bytes to the file being written; throws fslam::Error naming the file if they cannot be written.
using ChunkSink = std::function<void(const void* data, size_t size)>;

// Calls `write(sink)`, which passes the file's bytes to `sink` in chunks, then flushes and renames as above. For
// writers that produce their bytes piecewise (torch's OutputArchive::save_to(function)) without holding the whole
// file in memory.
void write_atomic_streamed(const std::filesystem::path& path, const std::function<void(const ChunkSink&)>& write);

// Removes the temporary files in `dir` (not below it) of writes whose process no longer runs (killed inside a
// write), with `target` only those of writes to dir/target; those of live processes stay. Returns how many were
// removed; a missing `dir` holds none.
int64_t remove_abandoned_temporaries(const std::filesystem::path& dir, const std::string& target = {});

}  // namespace fslam::base

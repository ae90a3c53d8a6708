// A torch::serialize archive (training checkpoint, model.fslam) written atomically (io/atomic_file.h), streamed into
// the temporary file: no second copy of the archive in memory.
#pragma once

#include <filesystem>

namespace torch::serialize {
class OutputArchive;
}

namespace fslam::io {

// Writes `archive` to `path` through base::write_atomic_streamed. A failed write (full disk, EFBIG, I/O error) is an
// fslam::Error naming the file and the cause; the previous file at `path` stays as it was.
void write_archive_atomic(torch::serialize::OutputArchive& archive, const std::filesystem::path& path);

}  // namespace fslam::io

#include "fslam/io/archive_file.h"

#include <torch/serialize/output-archive.h>

#include <exception>

#include "fslam/base/atomic_file.h"

namespace fslam::io {

// A write error must not reach torch's writer: a short write makes it throw, and throw again from its destructor
// (which finishes the zip) while unwinding: std::terminate. So the first error is kept, the rest of the archive
// swallowed, and the kept error, which names the file and the cause, thrown once save_to has returned.
void write_archive_atomic(torch::serialize::OutputArchive& archive, const std::filesystem::path& path) {
  base::write_atomic_streamed(path, [&](const base::ChunkSink& sink) {
    std::exception_ptr failure;
    archive.save_to([&](const void* data, size_t size) -> size_t {
      if (failure) return size;
      try {
        sink(data, size);
      } catch (...) {
        failure = std::current_exception();
      }
      return size;
    });
    if (failure) std::rethrow_exception(failure);
  });
}

}  // namespace fslam::io

#include "fslam/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include "fslam/util/check.h"

namespace fslam::io {
namespace {

std::filesystem::path temporary_path_for(const std::filesystem::path& path) {
  return path.parent_path() /
         (std::string(".") + path.filename().string() + ".tmp." + std::to_string(::getpid()));
}

// The data on disk before the rename: a full disk or an I/O error that the buffered writes did not report (delayed
// allocation) surfaces here, while the previous file is still in place.
void fsync_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  FSLAM_CHECK(fd >= 0, "cannot reopen '", path.string(), "' to flush it: ", std::strerror(errno));
  const int synced = ::fsync(fd);
  const int sync_errno = errno;
  ::close(fd);
  FSLAM_CHECK(synced == 0, "cannot flush '", path.string(), "' to disk: ", std::strerror(sync_errno));
}

}  // namespace

void write_atomic_with(const std::filesystem::path& path,
                       const std::function<void(const std::filesystem::path&)>& write) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path tmp = temporary_path_for(path);
  try {
    write(tmp);
    FSLAM_CHECK(std::filesystem::exists(tmp), "writing '", path.string(), "' produced no file");
    fsync_file(tmp);
    std::error_code error;
    std::filesystem::rename(tmp, path, error);
    FSLAM_CHECK(!error, "cannot rename '", tmp.string(), "' to '", path.string(), "': ", error.message());
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

void write_file_atomic(const std::filesystem::path& path, const std::string& contents) {
  write_atomic_with(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    FSLAM_CHECK(out.good(), "cannot open '", tmp.string(), "' for writing: ", std::strerror(errno));
    errno = 0;
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    FSLAM_CHECK(out.good(), "writing ", contents.size(), " bytes to '", tmp.string(), "' failed: ",
                errno != 0 ? std::strerror(errno) : "stream error", " (disk full?); '", path.string(),
                "' is unchanged");
  });
}

}  // namespace fslam::io

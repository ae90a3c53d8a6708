#include "fslam/base/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <system_error>
#include <thread>
#include <vector>

#include "fslam/util/check.h"

namespace fslam::base {
namespace {

constexpr const char* kTemporaryTag = ".tmp.";

std::filesystem::path temporary_path_for(const std::filesystem::path& path) {
  return path.parent_path() /
         (std::string(".") + path.filename().string() + kTemporaryTag + std::to_string(::getpid()));
}

// The process that writes the temporary file `name` (".<target>.tmp.<pid>"), or -1 for any other file (with
// `target` empty, for a file of any target).
pid_t writer_of_temporary(const std::string& name, const std::string& target) {
  const size_t tag = name.rfind(kTemporaryTag);
  if (name.empty() || name[0] != '.' || tag == std::string::npos || tag < 2) return -1;
  if (!target.empty() && name.compare(1, tag - 1, target) != 0) return -1;
  const std::string digits = name.substr(tag + std::strlen(kTemporaryTag));
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return static_cast<pid_t>(std::stol(digits));
}

// The test hook of atomic_file.h: FSLAM_TEST_SLOW_WRITE_MS, read on the first write.
void pause_inside_write_for_tests() {
  static const int64_t pause_ms = [] {
    const char* value = std::getenv("FSLAM_TEST_SLOW_WRITE_MS");
    return value != nullptr ? std::max<int64_t>(0, std::atoll(value)) : int64_t{0};
  }();
  if (pause_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms));
}

// The data on disk before the rename: a full disk or an I/O error that the buffered writes did not report (delayed
// allocation) surfaces here, while the previous file is still in place.
void fsync_fd(int fd, const std::filesystem::path& path) {
  FSLAM_CHECK(::fsync(fd) == 0, "cannot flush '", path.string(), "' to disk: ", std::strerror(errno));
}

void fsync_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  FSLAM_CHECK(fd >= 0, "cannot reopen '", path.string(), "' to flush it: ", std::strerror(errno));
  try {
    fsync_fd(fd, path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

// The parent directory, made if missing; a path under a regular file, or a directory that cannot be made, is named.
void make_parent_directory(const std::filesystem::path& path) {
  if (!path.has_parent_path()) return;
  std::error_code error;
  std::filesystem::create_directories(path.parent_path(), error);
  FSLAM_CHECK(!error, "cannot create the directory '", path.parent_path().string(), "' for '", path.string(),
              "': ", error.message());
}

// Renames `tmp` onto `path`, or removes `tmp` and rethrows if `produce` (which makes and flushes it) throws.
void replace_with(const std::filesystem::path& path, const std::filesystem::path& tmp,
                  const std::function<void()>& produce) {
  try {
    produce();
    std::error_code error;
    std::filesystem::rename(tmp, path, error);
    FSLAM_CHECK(!error, "cannot rename '", tmp.string(), "' to '", path.string(), "': ", error.message());
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

}  // namespace

void write_atomic_with(const std::filesystem::path& path,
                       const std::function<void(const std::filesystem::path&)>& write) {
  make_parent_directory(path);
  const std::filesystem::path tmp = temporary_path_for(path);
  replace_with(path, tmp, [&] {
    write(tmp);
    FSLAM_CHECK(std::filesystem::exists(tmp), "writing '", path.string(), "' produced no file");
    pause_inside_write_for_tests();
    fsync_file(tmp);
  });
}

void write_atomic_streamed(const std::filesystem::path& path, const std::function<void(const ChunkSink&)>& write) {
  make_parent_directory(path);
  const std::filesystem::path tmp = temporary_path_for(path);
  replace_with(path, tmp, [&] {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    FSLAM_CHECK(fd >= 0, "cannot open '", tmp.string(), "' for writing '", path.string(), "': ", std::strerror(errno));
    try {
      bool paused = false;
      const ChunkSink sink = [&](const void* data, size_t size) {
        const char* bytes = static_cast<const char*>(data);
        while (size > 0) {
          const ssize_t written = ::write(fd, bytes, size);
          if (written < 0 && errno == EINTR) continue;
          FSLAM_CHECK(written > 0, "writing '", tmp.string(),
                      "' failed: ", written < 0 ? std::strerror(errno) : "no bytes written", " (disk full?); '",
                      path.string(), "' is unchanged");
          bytes += written;
          size -= static_cast<size_t>(written);
        }
        if (!paused) {
          paused = true;
          pause_inside_write_for_tests();
        }
      };
      write(sink);
      if (!paused) pause_inside_write_for_tests();
      fsync_fd(fd, tmp);
    } catch (...) {
      ::close(fd);
      throw;
    }
    FSLAM_CHECK(::close(fd) == 0, "cannot close '", tmp.string(), "': ", std::strerror(errno), "; '", path.string(),
                "' is unchanged");
  });
}

void write_file_atomic(const std::filesystem::path& path, const std::string& contents) {
  write_atomic_streamed(path, [&](const ChunkSink& sink) { sink(contents.data(), contents.size()); });
}

int64_t remove_abandoned_temporaries(const std::filesystem::path& dir, const std::string& target) {
  std::error_code error;
  if (!std::filesystem::is_directory(dir, error)) return 0;
  std::vector<std::filesystem::path> abandoned;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const pid_t writer = writer_of_temporary(entry.path().filename().string(), target);
    if (writer <= 0) continue;
    const bool alive = ::kill(writer, 0) == 0 || errno == EPERM;
    if (!alive) abandoned.push_back(entry.path());
  }
  for (const std::filesystem::path& path : abandoned) {
    std::filesystem::remove(path, error);
    FSLAM_CHECK(!error, "cannot remove '", path.string(), "', the temporary file of a killed write: ", error.message());
  }
  return static_cast<int64_t>(abandoned.size());
}

}  // namespace fslam::base

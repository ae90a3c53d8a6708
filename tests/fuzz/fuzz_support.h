// Shared by the fuzz targets (docs/fuzzing.md): a scratch directory for the files the readers take, the split of one
// input into several files, and the rule of what a reader may do with bad input.
//
// Every reader takes a path, so a target writes the fuzz input to a file and calls the reader. A reader that
// rejects the input throws an exception with a message (fslam::Error naming the file, line or key): the correct
// outcome. Anything else -- a crash, a sanitizer report, an exception without a message, an allocation the input
// asked for (std::bad_alloc, std::length_error: a size taken from the file unchecked) -- aborts, which libFuzzer and
// the replay test report.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace fslam::fuzz {

// Separates the files of a multi-file input (seed files and the dictionaries use it too).
inline constexpr std::string_view kFileSeparator = "\n====\n";

// This process's scratch directory, removed at exit: under $FSLAM_FUZZ_TMP, else /dev/shm (no disk writes per
// input), else the system's temporary directory.
inline const std::filesystem::path& scratch_dir() {
  struct Scratch {
    std::filesystem::path path;
    Scratch() {
      std::filesystem::path root;
      if (const char* env = std::getenv("FSLAM_FUZZ_TMP"); env != nullptr && *env != '\0') {
        root = env;
      } else if (std::filesystem::is_directory("/dev/shm")) {
        root = "/dev/shm";
      } else {
        root = std::filesystem::temp_directory_path();
      }
      path = root / ("fslam-fuzz-" + std::to_string(::getpid()));
      std::filesystem::create_directories(path);
    }
    ~Scratch() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static const Scratch scratch;
  return scratch.path;
}

// An empty directory `name` inside the scratch directory (what the previous input left there is removed).
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path dir = scratch_dir() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_file(const std::filesystem::path& path, std::string_view bytes) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
}

// The input cut at every kFileSeparator: file k of a multi-file target is part k (missing parts are empty).
inline std::vector<std::string_view> split_files(const uint8_t* data, size_t size, size_t count) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < count) {
    const size_t end = rest.find(kFileSeparator);
    if (end == std::string_view::npos) break;
    parts.push_back(rest.substr(0, end));
    rest.remove_prefix(end + kFileSeparator.size());
  }
  parts.push_back(rest);
  parts.resize(count);
  return parts;
}

// Writes the non-empty parts to `dir` / names[k] (an empty part: no such file).
inline void write_parts(const std::filesystem::path& dir, const std::vector<std::string_view>& parts,
                        const std::vector<std::string>& names) {
  for (size_t k = 0; k < names.size() && k < parts.size(); ++k) {
    if (!parts[k].empty()) write_file(dir / names[k], parts[k]);
  }
}

[[noreturn]] inline void fail(const char* what, const char* message) {
  std::fprintf(stderr, "fuzz: the reader threw %s: '%s'\n", what, message);
  std::abort();
}

// Runs `read`; an exception with a message is a correct rejection of the input (see the header comment).
template <typename Read>
void expect_clean(Read&& read) {
  try {
    read();
  } catch (const std::bad_alloc& error) {
    fail("std::bad_alloc (a size from the input used unchecked?)", error.what());
  } catch (const std::length_error& error) {
    fail("std::length_error (a size from the input used unchecked?)", error.what());
  } catch (const std::exception& error) {
    if (std::strlen(error.what()) == 0) fail("an exception without a message", "");
  }
}

}  // namespace fslam::fuzz

#include "fslam/base/run_stats_file.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <utility>

#include "fslam/base/atomic_file.h"
#include "fslam/base/json_value.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

std::string json_string(const std::string& text) {
  std::ostringstream out;
  out << '"';
  for (const char c : text) {
    if (c == '"' || c == '\\')
      out << '\\' << c;
    else if (c == '\n')
      out << "\\n";
    else if (static_cast<unsigned char>(c) < 0x20)
      out << ' ';
    else
      out << c;
  }
  out << '"';
  return out.str();
}

// The four stages in the file's order, with the field each one fills.
std::pair<const char*, double StageTimes::*> const kStages[] = {{"motion_filter", &StageTimes::motion_filter},
                                                                {"frontend", &StageTimes::frontend},
                                                                {"backend", &StageTimes::backend},
                                                                {"filler", &StageTimes::filler}};

}  // namespace

std::string format_run_stats(const RunStats& stats) {
  std::ostringstream out;
  out << std::setprecision(6);
  out << "{\n"
      << "  \"flow_source\": " << json_string(stats.flow_source) << ",\n"
      << "  \"frames\": " << stats.frames << ",\n"
      << "  \"keyframes\": " << stats.keyframes << ",\n"
      << "  \"removed_keyframes\": " << stats.removed_keyframes << ",\n"
      << "  \"edges\": " << stats.edges << ",\n"
      << "  \"seconds\": " << stats.seconds << ",\n"
      << "  \"fps\": " << stats.fps() << ",\n"
      << "  \"stages\": {\n";
  for (std::size_t k = 0; k < 4; ++k) {
    const double seconds = stats.times.*kStages[k].second;
    out << "    \"" << kStages[k].first << "\": {\"seconds\": " << seconds << ", \"fps\": " << stats.stage_fps(seconds)
        << "}" << (k + 1 < 4 ? "," : "") << "\n";
  }
  out << "  },\n"
      << "  \"peak_rss_bytes\": " << stats.peak_rss_bytes << ",\n"
      << "  \"peak_cuda_bytes\": " << stats.peak_cuda_bytes << ",\n"
      << "  \"host_syncs\": " << stats.host_syncs << ",\n"
      << "  \"message\": " << json_string(stats.message) << "\n"
      << "}\n";
  return out.str();
}

void write_run_stats(const std::filesystem::path& path, const RunStats& stats) {
  base::write_file_atomic(path, format_run_stats(stats));
}

RunStatsFile read_run_stats(const std::filesystem::path& path) {
  const std::string file = "run statistics " + path.string();
  FSLAM_CHECK(std::filesystem::is_regular_file(path), file, " do not exist");
  std::ifstream in(path, std::ios::binary);
  FSLAM_CHECK(in.good(), file, ": cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  const JsonValue root = parse_json(text.str(), file);
  FSLAM_CHECK(root.type == JsonValue::Type::kObject, file, ": expected a JSON object");

  RunStatsFile read;
  const auto present = [&](const char* key) {
    if (!root.has(key) || root.at(key).type == JsonValue::Type::kNull) return false;
    read.keys.insert(key);
    return true;
  };
  const auto number = [&](const JsonValue& value, const std::string& key, double min) {
    FSLAM_CHECK(value.type == JsonValue::Type::kNumber, file, ": \"", key, "\" is not a number");
    FSLAM_CHECK(std::isfinite(value.number) && value.number >= min, file, ": \"", key,
                "\" must be a finite number >= ", min, ", got ", value.number);
    return value.number;
  };
  const auto count = [&](const char* key, int64_t& field, double min = 0) {
    if (!present(key)) return;
    const double value = number(root.at(key), key, min);
    FSLAM_CHECK(value == std::floor(value) && value < 9.2e18, file, ": \"", key, "\" must be an integer, got ", value);
    field = static_cast<int64_t>(value);
  };
  const auto text_field = [&](const char* key, std::string& field) {
    if (!present(key)) return;
    FSLAM_CHECK(root.at(key).type == JsonValue::Type::kString, file, ": \"", key, "\" is not a string");
    field = root.at(key).string;
  };
  RunStats& s = read.stats;
  text_field("flow_source", s.flow_source);
  count("frames", s.frames);
  count("keyframes", s.keyframes);
  count("removed_keyframes", s.removed_keyframes);
  count("edges", s.edges);
  if (present("seconds")) s.seconds = number(root.at("seconds"), "seconds", 0);
  if (present("fps")) read.fps = number(root.at("fps"), "fps", 0);
  if (present("stages")) {
    const JsonValue& stages = root.at("stages");
    FSLAM_CHECK(stages.type == JsonValue::Type::kObject, file, ": \"stages\" is not an object");
    for (const auto& [name, field] : kStages) {
      if (!stages.has(name)) continue;
      const JsonValue& stage = stages.at(name);
      const std::string key = std::string("stages.") + name + ".seconds";
      FSLAM_CHECK(stage.type == JsonValue::Type::kObject && stage.has("seconds"), file, ": \"", key, "\" is missing");
      s.times.*field = number(stage.at("seconds"), key, 0);
    }
  }
  count("peak_rss_bytes", s.peak_rss_bytes, -1);
  count("peak_cuda_bytes", s.peak_cuda_bytes, -1);
  count("host_syncs", s.host_syncs);
  text_field("message", s.message);
  return read;
}

}  // namespace fslam::base

#include "fslam/base/json_value.h"

#include <cstdlib>

#include "fslam/util/check.h"

namespace fslam::base {
namespace {

class Parser {
 public:
  Parser(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  JsonValue document() {
    JsonValue value = parse_value();
    skip_space();
    fail_unless(pos_ == text_.size(), "text after the value");
    return value;
  }

 private:
  void fail_unless(bool ok, const char* what) const {
    FSLAM_CHECK(ok, source_, ": malformed JSON at byte ", pos_, ": ", what);
  }
  void skip_space() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\n' || text_[pos_] == '\r' || text_[pos_] == '\t'))
      ++pos_;
  }
  bool consume(char c) {
    skip_space();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool consume_word(const char* word) {
    const std::string w(word);
    if (text_.compare(pos_, w.size(), w) != 0) return false;
    pos_ += w.size();
    return true;
  }
  std::string parse_string() {
    fail_unless(consume('"'), "expected a string");
    std::string out;
    while (true) {
      fail_unless(pos_ < text_.size(), "unterminated string");
      const char c = text_[pos_++];
      if (c == '"') return out;
      if (c != '\\') {
        out += c;
        continue;
      }
      fail_unless(pos_ < text_.size(), "unterminated escape");
      const char e = text_[pos_++];
      const std::string simple = "\"\\/bfnrt", replacement = "\"\\/\b\f\n\r\t";
      if (const std::size_t k = simple.find(e); k != std::string::npos) {
        out += replacement[k];
      } else {
        fail_unless(e == 'u' && pos_ + 4 <= text_.size(), "bad escape");
        const long code = std::strtol(text_.substr(pos_, 4).c_str(), nullptr, 16);
        pos_ += 4;
        out += code < 128 ? static_cast<char>(code) : '?';
      }
    }
  }
  JsonValue parse_value() {
    skip_space();
    fail_unless(pos_ < text_.size(), "unexpected end");
    JsonValue v;
    const char c = text_[pos_];
    if (c == '{') {
      ++pos_;
      v.type = JsonValue::Type::kObject;
      if (consume('}')) return v;
      do {
        skip_space();
        std::string key = parse_string();
        fail_unless(consume(':'), "expected ':'");
        v.object.emplace_back(std::move(key), parse_value());
      } while (consume(','));
      fail_unless(consume('}'), "expected ',' or '}'");
    } else if (c == '[') {
      ++pos_;
      v.type = JsonValue::Type::kArray;
      if (consume(']')) return v;
      do v.array.push_back(parse_value());
      while (consume(','));
      fail_unless(consume(']'), "expected ',' or ']'");
    } else if (c == '"') {
      v.type = JsonValue::Type::kString;
      v.string = parse_string();
    } else if (consume_word("true") || consume_word("false")) {
      v.type = JsonValue::Type::kBool;
      v.boolean = c == 't';
    } else if (consume_word("null")) {
      v.type = JsonValue::Type::kNull;
    } else {
      const char* begin = text_.c_str() + pos_;
      char* end = nullptr;
      v.type = JsonValue::Type::kNumber;
      v.number = std::strtod(begin, &end);
      fail_unless(end != begin, "expected a value");
      pos_ += static_cast<std::size_t>(end - begin);
    }
    return v;
  }

  const std::string& text_;
  const std::string& source_;
  std::size_t pos_ = 0;
};

}  // namespace

bool JsonValue::has(const std::string& key) const {
  if (type != Type::kObject) return false;
  for (const auto& [name, value] : object)
    if (name == key) return true;
  return false;
}

const JsonValue& JsonValue::at(const std::string& key, const std::string& context) const {
  FSLAM_CHECK(type == Type::kObject, context, ": expected an object holding '", key, "'");
  for (const auto& [name, value] : object)
    if (name == key) return value;
  throw Error(context + ": key '" + key + "' missing");
}

double JsonValue::as_number(const std::string& context) const {
  FSLAM_CHECK(type == Type::kNumber, context, ": expected a number");
  return number;
}

const std::string& JsonValue::as_string(const std::string& context) const {
  FSLAM_CHECK(type == Type::kString, context, ": expected a string");
  return string;
}

JsonValue parse_json(const std::string& text, const std::string& source) {
  return Parser(text, source).document();
}

}  // namespace fslam::base

#include "json.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>

namespace saic::web {

void JsonWriter::Separate() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!first_.empty()) {
    if (!first_.back()) out_ += ',';
    first_.back() = false;
  }
}

JsonWriter& JsonWriter::BeginObject() {
  Separate();
  out_ += '{';
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::EndObject() {
  out_ += '}';
  first_.pop_back();
  return *this;
}
JsonWriter& JsonWriter::BeginArray() {
  Separate();
  out_ += '[';
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::EndArray() {
  out_ += ']';
  first_.pop_back();
  return *this;
}
JsonWriter& JsonWriter::Key(std::string_view key) {
  String(key);
  out_ += ':';
  after_key_ = true;
  return *this;
}
JsonWriter& JsonWriter::String(std::string_view value) {
  Separate();
  out_ += '"';
  for (char c : value) {
    switch (c) {
      case '"':
        out_ += "\\\"";
        break;
      case '\\':
        out_ += "\\\\";
        break;
      case '\n':
        out_ += "\\n";
        break;
      case '\r':
        out_ += "\\r";
        break;
      case '\t':
        out_ += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out_ += buf;
        } else {
          out_ += c;
        }
    }
  }
  out_ += '"';
  return *this;
}
JsonWriter& JsonWriter::Number(double value) {
  if (!std::isfinite(value)) return Null();
  Separate();
  char buf[32];  // the shortest text that reads back as the same double
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  out_.append(buf, r.ptr);
  return *this;
}
JsonWriter& JsonWriter::Int(std::int64_t value) {
  Separate();
  out_ += std::to_string(value);
  return *this;
}
JsonWriter& JsonWriter::Uint(std::uint64_t value) {
  Separate();
  out_ += std::to_string(value);
  return *this;
}
JsonWriter& JsonWriter::Bool(bool value) {
  Separate();
  out_ += value ? "true" : "false";
  return *this;
}
JsonWriter& JsonWriter::Null() {
  Separate();
  out_ += "null";
  return *this;
}
JsonWriter& JsonWriter::Raw(std::string_view json) {
  Separate();
  out_ += json;
  return *this;
}

namespace {

// A cursor over the body; every Read* returns nullopt (and sets error) on failure.
class Cursor {
 public:
  explicit Cursor(std::string_view s) : s_(s) {}
  void SkipSpace() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r'))
      ++i_;
  }
  bool At(char c) {
    SkipSpace();
    return i_ < s_.size() && s_[i_] == c;
  }
  bool Eat(char c) {
    if (!At(c)) return false;
    ++i_;
    return true;
  }
  bool End() {
    SkipSpace();
    return i_ == s_.size();
  }
  std::size_t pos() const { return i_; }
  // A string without escapes other than \" and \\ (field names are plain words).
  std::optional<std::string> ReadString() {
    if (!Eat('"')) return std::nullopt;
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        if (i_ >= s_.size() || (s_[i_] != '"' && s_[i_] != '\\')) return std::nullopt;
        c = s_[i_++];
      } else if (static_cast<unsigned char>(c) < 0x20) {
        return std::nullopt;
      }
      out += c;
    }
    if (i_ >= s_.size()) return std::nullopt;
    ++i_;
    return out;
  }
  // A JSON number (RFC 8259 grammar), as a double.
  std::optional<double> ReadNumber() {
    SkipSpace();
    const std::size_t start = i_;
    auto digits = [&] {
      const std::size_t d = i_;
      while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') ++i_;
      return i_ > d;
    };
    if (i_ < s_.size() && s_[i_] == '-') ++i_;
    if (i_ < s_.size() && s_[i_] == '0')
      ++i_;
    else if (!digits())
      return Reset(start);
    if (i_ < s_.size() && s_[i_] == '.') {
      ++i_;
      if (!digits()) return Reset(start);
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      ++i_;
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
      if (!digits()) return Reset(start);
    }
    const std::string text(s_.substr(start, i_ - start));
    const double v = std::strtod(text.c_str(), nullptr);
    if (!std::isfinite(v)) return Reset(start);
    return v;
  }
  // Skips any JSON value that is not a number (to name it in the message): its first word.
  std::string_view Word() {
    SkipSpace();
    const std::size_t start = i_;
    while (i_ < s_.size() && s_[i_] != ',' && s_[i_] != '}' && i_ - start < 16) ++i_;
    return s_.substr(start, i_ - start);
  }

 private:
  std::optional<double> Reset(std::size_t start) {
    i_ = start;
    return std::nullopt;
  }
  std::string_view s_;
  std::size_t i_ = 0;
};

std::string Range(const char* field, double v, const char* range) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s %g is out of range (%s)", field, v, range);
  return buf;
}

}  // namespace

std::variant<ChannelRequest, std::string> ParseChannelRequest(std::string_view body) {
  if (body.size() > kMaxChannelBody)
    return "body too large: " + std::to_string(body.size()) + " bytes, at most " +
           std::to_string(kMaxChannelBody);
  Cursor in(body);
  if (!in.Eat('{'))
    return std::string("not a JSON object: {\"bits\": 1, \"erasure\": 0, \"flip\": 0}");
  ChannelRequest r;
  bool have_bits = false, have_erasure = false, have_flip = false, have_agent = false;
  if (!in.Eat('}')) {
    while (true) {
      const auto key = in.ReadString();
      if (!key) return "not JSON: a field name expected at byte " + std::to_string(in.pos());
      if (!in.Eat(':')) return "not JSON: ':' expected after \"" + *key + "\"";
      bool* seen = *key == "bits"      ? &have_bits
                   : *key == "erasure" ? &have_erasure
                   : *key == "flip"    ? &have_flip
                   : *key == "agent"   ? &have_agent
                                       : nullptr;
      if (seen == nullptr) return "unknown field \"" + *key + "\" (bits, erasure, flip, agent)";
      if (*seen) return "field \"" + *key + "\" given twice";
      *seen = true;
      const auto v = in.ReadNumber();
      if (!v) return "\"" + *key + "\" is not a number: " + std::string(in.Word());
      if (*key == "bits") {
        if (*v < 0 || *v > kMaxBudget) return Range("bits", *v, "0..30");
        if (std::floor(*v) != *v) return Range("bits", *v, "a whole number of bits, 0..30");
        r.bits = static_cast<int>(*v);
      } else if (*key == "agent") {
        if (*v < 1 || *v > kMaxAgents || std::floor(*v) != *v)
          return Range("agent", *v, "an agent id, 1..4");
        r.agent = static_cast<int>(*v);
      } else if (*key == "erasure") {
        if (!(*v >= 0 && *v <= 1)) return Range("erasure", *v, "a probability, 0..1");
        r.erasure = *v;
      } else {
        if (!(*v >= 0 && *v <= 1)) return Range("flip", *v, "a probability, 0..1");
        r.flip = *v;
      }
      if (in.Eat(',')) continue;
      if (in.Eat('}')) break;
      return "not JSON: ',' or '}' expected at byte " + std::to_string(in.pos());
    }
  }
  if (!in.End()) return "not JSON: text after the object at byte " + std::to_string(in.pos());
  if (!have_bits) return std::string("field \"bits\" is missing (the budget C, 0..30)");
  return r;
}

}  // namespace saic::web

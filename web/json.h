// JSON for saic-web's API (web/README.md): a writer for the state and the events, and the
// strict reader of POST /api/channel's body, a flat object of numbers. Nothing else of JSON is
// read, so the reader is small and says exactly what is wrong with a body.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace saic::web {

// Appends JSON text; commas between members and elements come by themselves. Non-finite
// numbers are written as null (JSON has none).
class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(std::string_view key);
  JsonWriter& String(std::string_view value);
  JsonWriter& Number(double value);
  JsonWriter& Int(std::int64_t value);
  JsonWriter& Uint(std::uint64_t value);
  JsonWriter& Bool(bool value);
  JsonWriter& Null();
  // Text that is JSON already (a member written by another writer).
  JsonWriter& Raw(std::string_view json);

  const std::string& str() const { return out_; }
  std::string Take() { return std::move(out_); }

 private:
  void Separate();
  std::string out_;
  std::vector<bool> first_;  // per open object or array: no member written yet
  bool after_key_ = false;
};

// The body of POST /api/channel: {"bits": C, "erasure": e, "flip": f, "agent": I}, what
// `saic-ctl channel set [--agent I] --bits C --erasure e --flip f` sends (erasure and flip
// default to 0, as there; without "agent" C is every sender's budget, with it sender I's, the
// others' kept).
struct ChannelRequest {
  int bits = 0;
  double erasure = 0.0;
  double flip = 0.0;
  int agent = 0;  // 0: every sender; else 1..kMaxAgents (the run's K: checked by the node)
};
inline constexpr std::size_t kMaxChannelBody = 1024;  // bytes
inline constexpr int kMaxBudget = 30;                 // ChannelParams: 0..30 bits
inline constexpr int kMaxAgents = 4;                  // saic::kMaxAgents: agent ids 1..4

// The request, or a message that names what is wrong: not JSON, not an object, an unknown or
// repeated field, a value that is not a number, out of range, a body too large.
std::variant<ChannelRequest, std::string> ParseChannelRequest(std::string_view body);

}  // namespace saic::web

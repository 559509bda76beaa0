#include "saic/dds/error.h"

#include <utility>

namespace saic::dds {
namespace {
std::string Message(const std::string& call, dds_return_t code, const std::string& subject) {
  std::string m = call + " failed";
  if (!subject.empty()) m += " on " + subject;
  m += ": ";
  m += dds_strretcode(code);
  m += " (code " + std::to_string(code) + ")";
  return m;
}
}  // namespace

Error::Error(std::string call, dds_return_t code, std::string subject)
    : std::runtime_error(Message(call, code, subject)),
      call_(std::move(call)),
      code_(code),
      subject_(std::move(subject)) {}

namespace detail {
void Throw(const char* call, dds_return_t code, std::string_view subject) {
  throw Error(call, code, std::string(subject));
}
}  // namespace detail

}  // namespace saic::dds

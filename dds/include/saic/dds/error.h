// Error policy of the DDS layer (style lesson 5).
//
// Every dds_* return code is checked at the call site with Check(). A negative code throws
// saic::dds::Error, whose message names the call, Cyclone's text for the code (dds_strretcode)
// and the entity or topic it concerned, e.g.
//   dds_create_writer failed on writer of topic 'saic_observation': Already Deleted (code -9)
// Destructors never throw: a failed dds_delete there is logged and ignored.
#pragma once

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace saic::dds {

class Error : public std::runtime_error {
 public:
  Error(std::string call, dds_return_t code, std::string subject);

  const std::string& call() const { return call_; }        // e.g. "dds_create_writer"
  dds_return_t code() const { return code_; }              // DDS_RETCODE_*, negative
  const std::string& subject() const { return subject_; }  // e.g. "topic 'saic_observation'"

 private:
  std::string call_;
  dds_return_t code_;
  std::string subject_;
};

namespace detail {
[[noreturn]] void Throw(const char* call, dds_return_t code, std::string_view subject);
}  // namespace detail

// Returns rc (an entity handle, a count or DDS_RETCODE_OK) when it is not an error; throws
// Error otherwise. dds_entity_t and dds_return_t are the same type, so this serves both.
inline dds_return_t Check(dds_return_t rc, const char* call, std::string_view subject) {
  if (rc < 0) detail::Throw(call, rc, subject);
  return rc;
}

}  // namespace saic::dds

// Writer<T>: a data writer of Topic<T>, created in a Publisher (whose partitions it inherits) or
// directly in a Participant (default partition). Without a Qos it inherits the topic's.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "saic/dds/entity.h"
#include "saic/dds/error.h"
#include "saic/dds/qos.h"
#include "saic/dds/topic.h"

namespace saic::dds {

namespace detail {
// Blocks until `done()` holds, `timeout` passes or a shutdown signal arrives (waitset.h);
// `status` is the communication status that can change `done()`'s answer, and `done` must read
// it (dds_get_*_status), which resets the status condition the wait is on.
bool WaitForStatus(const Entity& entity, std::uint32_t status, const std::function<bool()>& done,
                   dds_duration_t timeout);
std::uint32_t MatchedReaders(const Entity& writer);
std::uint32_t MatchedWriters(const Entity& reader);
// The USER_DATA of every reader matched with `writer` now (empty strings for untagged ones).
std::vector<std::string> MatchedReaderUserData(const Entity& writer);
}  // namespace detail

template <DdsType T>
class Writer : public Entity {
 public:
  Writer(const Entity& parent, const Topic<T>& topic) : Writer(parent, topic, nullptr) {}
  Writer(const Entity& parent, const Topic<T>& topic, const Qos& qos)
      : Writer(parent, topic, &qos) {}

  // Publishes one sample. With a reliable keep-all QoS a full history blocks for up to the
  // reliability's max_blocking time and then throws (code DDS_RETCODE_TIMEOUT).
  void Write(const T& sample) { Check(dds_write(handle(), &sample), "dds_write", description()); }
  // Disposes the sample's instance (readers see it as not alive).
  void Dispose(const T& sample) {
    Check(dds_dispose(handle(), &sample), "dds_dispose", description());
  }

  std::uint32_t matched_readers() const { return detail::MatchedReaders(*this); }
  // Waits until at least n readers are matched; false on timeout or shutdown.
  bool WaitForReaders(std::uint32_t n, dds_duration_t timeout) const {
    return detail::WaitForStatus(
        *this, DDS_PUBLICATION_MATCHED_STATUS,
        [this, n] { return detail::MatchedReaders(*this) >= n; }, timeout);
  }
  // Waits until a reader whose USER_DATA is `tag` is matched; false on timeout or shutdown.
  // Unlike a count, this tells one particular reader from the others: a killed process's reader
  // stays matched until its participant's lease (10 s) runs out, so a count may already be
  // reached while the reader meant (its restarted successor's) is still being discovered.
  bool WaitForTaggedReader(const std::string& tag, dds_duration_t timeout) const {
    return detail::WaitForStatus(
        *this, DDS_PUBLICATION_MATCHED_STATUS,
        [this, &tag] {
          (void)detail::MatchedReaders(*this);  // resets the status condition
          for (const auto& d : detail::MatchedReaderUserData(*this))
            if (d == tag) return true;
          return false;
        },
        timeout);
  }
  // Waits until every matched reliable reader acknowledged everything written; false on timeout.
  bool WaitForAcks(dds_duration_t timeout) const {
    const dds_return_t rc = dds_wait_for_acks(handle(), timeout);
    if (rc == DDS_RETCODE_TIMEOUT) return false;
    Check(rc, "dds_wait_for_acks", description());
    return true;
  }
  const std::string& topic_name() const { return topic_name_; }

 private:
  Writer(const Entity& parent, const Topic<T>& topic, const Qos* qos)
      : Entity(0, "writer of topic '" + topic.name() + "'"), topic_name_(topic.name()) {
    Adopt(Check(dds_create_writer(parent.handle(), topic.handle(),
                                  qos != nullptr ? qos->get() : nullptr, nullptr),
                "dds_create_writer", description()));
  }
  std::string topic_name_;
};

}  // namespace saic::dds

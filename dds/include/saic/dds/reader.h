// Reader<T>: a data reader of Topic<T>, created in a Subscriber (whose partitions it inherits)
// or directly in a Participant. Without a Qos it inherits the topic's.
//
// Samples<T> is the reader's destination: a std::vector<T> of samples plus their sample infos,
// allocated once and reused by every Take/Read (Cyclone grows a sample's sequence buffers as
// needed and the next take reuses them; the destructor frees them). Loan<T> takes without a
// copy into Cyclone's own buffers and returns them when it goes out of scope.
//
// Reading pattern (cyclonedds-notes.md): a WaitSet waits on condition(), then take until the
// reader is empty, because DATA_AVAILABLE resets on each take and a partial read strands samples:
//   while (reader.Take(samples) > 0) for (i...) if (samples.valid(i)) Handle(samples[i]);
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "saic/dds/entity.h"
#include "saic/dds/error.h"
#include "saic/dds/qos.h"
#include "saic/dds/topic.h"
#include "saic/dds/writer.h"  // detail::WaitForStatus

namespace saic::dds {

template <DdsType T>
class Reader;

template <DdsType T>
class Samples {
 public:
  explicit Samples(std::size_t capacity = 16)
      : data_(capacity == 0 ? 1 : capacity), ptrs_(data_.size()), infos_(data_.size()) {
    for (std::size_t i = 0; i < data_.size(); ++i)
      ptrs_[i] = &data_[i];  // value-initialized: zeros
  }
  ~Samples() {
    for (auto& s : data_) dds_sample_free(&s, TypeSupport<T>::descriptor(), DDS_FREE_CONTENTS);
  }
  Samples(const Samples&) = delete;
  Samples& operator=(const Samples&) = delete;

  std::size_t capacity() const { return data_.size(); }
  // Samples of the last Take/Read, with and without data.
  std::size_t size() const { return size_; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  const dds_sample_info_t& info(std::size_t i) const { return infos_[i]; }
  // False for a sample that only reports an instance state change (dispose, no writers).
  bool valid(std::size_t i) const { return infos_[i].valid_data; }

 private:
  friend class Reader<T>;
  std::vector<T> data_;
  std::vector<void*> ptrs_;
  std::vector<dds_sample_info_t> infos_;
  std::size_t size_ = 0;
};

template <DdsType T>
class Loan {
 public:
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;
  Loan(Loan&& o) noexcept
      : reader_(o.reader_), ptrs_(std::move(o.ptrs_)), infos_(std::move(o.infos_)), size_(o.size_) {
    o.size_ = 0;
  }
  ~Loan() {
    if (size_ > 0) (void)dds_return_loan(reader_, ptrs_.data(), static_cast<int32_t>(size_));
  }

  std::size_t size() const { return size_; }
  const T& operator[](std::size_t i) const { return *static_cast<const T*>(ptrs_[i]); }
  const dds_sample_info_t& info(std::size_t i) const { return infos_[i]; }
  bool valid(std::size_t i) const { return infos_[i].valid_data; }

 private:
  friend class Reader<T>;
  Loan(dds_entity_t reader, std::size_t max) : reader_(reader), ptrs_(max, nullptr), infos_(max) {}
  dds_entity_t reader_;
  std::vector<void*> ptrs_;
  std::vector<dds_sample_info_t> infos_;
  std::size_t size_ = 0;
};

template <DdsType T>
class Reader : public Entity {
 public:
  Reader(const Entity& parent, const Topic<T>& topic) : Reader(parent, topic, nullptr) {}
  Reader(const Entity& parent, const Topic<T>& topic, const Qos& qos)
      : Reader(parent, topic, &qos) {}
  // The read condition is a child of the reader: Cyclone deletes it with the reader.

  // Takes up to samples.capacity() samples; returns how many (also those without data).
  std::size_t Take(Samples<T>& samples) {
    samples.size_ = Receive(dds_take, samples, "dds_take");
    return samples.size_;
  }
  // Like Take, but leaves the samples in the reader (marked read); condition() stays
  // triggered while they are there, so a WaitSet loop should Take.
  std::size_t Read(Samples<T>& samples) {
    samples.size_ = Receive(dds_read, samples, "dds_read");
    return samples.size_;
  }
  // Takes up to `max` samples as a loan of Cyclone's buffers, returned when the Loan dies.
  Loan<T> TakeLoan(std::size_t max = 16) {
    Loan<T> loan(handle(), max);
    loan.size_ = static_cast<std::size_t>(Check(
        dds_take(handle(), loan.ptrs_.data(), loan.infos_.data(), max, static_cast<uint32_t>(max)),
        "dds_take (loan)", description()));
    return loan;
  }

  // A read condition for any sample state: attach it to a WaitSet.
  dds_entity_t condition() const { return condition_; }

  std::uint32_t matched_writers() const { return detail::MatchedWriters(*this); }
  // Waits until at least n writers are matched; false on timeout or shutdown.
  bool WaitForWriters(std::uint32_t n, dds_duration_t timeout) const {
    return detail::WaitForStatus(
        *this, DDS_SUBSCRIPTION_MATCHED_STATUS,
        [this, n] { return detail::MatchedWriters(*this) >= n; }, timeout);
  }
  // Liveliness of the matched writers (alive_count drops when a writer's process dies).
  dds_liveliness_changed_status_t liveliness() const {
    dds_liveliness_changed_status_t s{};
    Check(dds_get_liveliness_changed_status(handle(), &s), "dds_get_liveliness_changed_status",
          description());
    return s;
  }
  const std::string& topic_name() const { return topic_name_; }

 private:
  using ReceiveFn = dds_return_t (*)(dds_entity_t, void**, dds_sample_info_t*, size_t, uint32_t);

  // Every reader is bounded (Qos::Bounded): the given QoS, or the topic's, with resource limits.
  Reader(const Entity& parent, const Topic<T>& topic, const Qos* qos)
      : Entity(0, "reader of topic '" + topic.name() + "'"), topic_name_(topic.name()) {
    Qos bounded = qos != nullptr ? *qos : Qos::Of(topic.handle());
    bounded.Bounded();
    Adopt(Check(dds_create_reader(parent.handle(), topic.handle(), bounded.get(), nullptr),
                "dds_create_reader", description()));
    condition_ = Check(dds_create_readcondition(handle(), DDS_ANY_STATE),
                       "dds_create_readcondition", description());
  }

  std::size_t Receive(ReceiveFn fn, Samples<T>& s, const char* call) {
    const std::size_t n = s.capacity();
    return static_cast<std::size_t>(
        Check(fn(handle(), s.ptrs_.data(), s.infos_.data(), n, static_cast<uint32_t>(n)), call,
              description()));
  }

  std::string topic_name_;
  dds_entity_t condition_ = 0;
};

}  // namespace saic::dds

// Helpers for Cyclone's C sequences (struct { _maximum, _length, _buffer, _release }).
//
// Writing: Borrow(sample.lanes, vec) points the sequence at vec's elements without copying;
// Cyclone only reads it during dds_write, and _release = false keeps dds_sample_free away from
// it. Reading: View(sample.lanes) is a span over what Cyclone deserialized.
#pragma once

#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

namespace saic::dds {

template <class Seq>
using SequenceElement = std::remove_pointer_t<decltype(std::declval<Seq&>()._buffer)>;

template <class Seq>
std::span<const SequenceElement<Seq>> View(const Seq& seq) {
  if (seq._buffer == nullptr) return {};
  return {seq._buffer, seq._length};
}

template <class Seq>
void Borrow(Seq& seq, std::vector<SequenceElement<Seq>>& elements) {
  seq._buffer = elements.data();
  seq._length = static_cast<std::uint32_t>(elements.size());
  seq._maximum = seq._length;
  seq._release = false;
}

}  // namespace saic::dds

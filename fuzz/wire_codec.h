// The byte format of the wire fuzzers (fuzz/wire_fuzz.cc) and of their seeds
// (fuzz/make_seeds.cc): a topic sample and the context it is checked against, built field by
// field from the fuzz input, front to back, so that every field takes every value.
//
//   input = context fields, then the sample's fields in IDL order, then (batch types) a
//           companion span of lane entries for the cross checks
//
// Integers and doubles are their raw little-endian bytes (any bit pattern: NaN, infinities);
// enums are raw 32-bit values (unknown ones too; stored with memcpy, never loaded as the enum);
// bounded strings are raw bytes, NUL or not; a sequence is a 32-bit length, then its elements
// if the length is within the IDL bound. A longer length is kept as it is, with a buffer of at
// most 3 elements or none: a validator that reads an element before rejecting the length
// reads out of bounds (AddressSanitizer). Booleans are the low bit of a byte: Cyclone's
// deserializer refuses any other value (dds_stream_normalize, checked for 0.10.2), so a bool
// that is neither 0 nor 1 never reaches a reader. Past the end of the input every byte is 0.
//
// The context (StepContext and the control contexts) is ours, not the wire's: it is built in
// its valid ranges, and its `match` bits copy the sample's run, phase, tick, agent (and for a
// codebook its scheme, B, grid and goal) into it, so that the fuzzer gets past the header
// checks to the per-entry ones.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "saic/dds/types.h"
#include "saic/dds/validate.h"

namespace saic::fuzz {

class ByteReader {
 public:
  static constexpr bool kReading = true;
  ByteReader(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size) {}

  template <class T>
  void Raw(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    unsigned char buf[sizeof(T)] = {};
    const std::size_t n = std::min(sizeof(T), static_cast<std::size_t>(end_ - p_));
    if (n > 0) std::memcpy(buf, p_, n);
    p_ += n;
    std::memcpy(&v, buf, sizeof(T));
  }
  void Bool(bool& v) {
    std::uint8_t b = 0;
    Raw(b);
    v = (b & 1u) != 0;
  }
  template <class E>
  void Enum(E& e) {
    static_assert(std::is_enum_v<E> && sizeof(E) == sizeof(std::int32_t));
    std::int32_t raw = 0;
    Raw(raw);
    std::memcpy(&e, &raw, sizeof raw);
  }
  template <std::size_t N>
  void Chars(char (&s)[N]) {
    Raw(s);
  }
  // A sequence: `storage` owns the elements, `seq` points at them.
  template <class S, class T, class F>
  void Seq(S& seq, std::vector<T>& storage, std::uint32_t bound, F&& fields) {
    std::uint32_t n = 0;
    Raw(n);
    if (n <= bound) {
      storage.assign(n, T{});
      for (T& e : storage) fields(*this, e);
      seq._buffer = storage.empty() ? nullptr : storage.data();
    } else {  // longer than the IDL allows: the buffer does not hold `n` elements
      storage.assign(n % 4, T{});
      seq._buffer = (n & 1u) || storage.empty() ? nullptr : storage.data();
    }
    seq._length = n;
    seq._maximum = n;
    seq._release = false;
  }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

class ByteWriter {
 public:
  static constexpr bool kReading = false;

  template <class T>
  void Raw(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
    bytes.insert(bytes.end(), b, b + sizeof(T));
  }
  void Bool(const bool& v) { Raw(static_cast<std::uint8_t>(v ? 1 : 0)); }
  template <class E>
  void Enum(const E& e) {
    std::int32_t raw = 0;
    std::memcpy(&raw, &e, sizeof raw);
    Raw(raw);
  }
  template <std::size_t N>
  void Chars(const char (&s)[N]) {
    bytes.insert(bytes.end(), s, s + N);
  }
  template <class S, class T, class F>
  void Seq(S& seq, std::vector<T>&, std::uint32_t, F&& fields) {
    Raw(seq._length);
    for (std::uint32_t k = 0; k < seq._length; ++k) fields(*this, seq._buffer[k]);
  }

  std::vector<std::uint8_t> bytes;
};

// --- the samples' fields, in IDL order ---------------------------------------------------------

template <class IO>
void Fields(IO& io, msg::ObservationLane& o) {
  io.Raw(o.reward);
  io.Raw(o.episode);
  io.Raw(o.step);
  io.Raw(o.lane);
  io.Raw(o.cell);
  io.Bool(o.pending);
  io.Bool(o.terminated);
  io.Bool(o.truncated);
  io.Bool(o.stuck);
  io.Bool(o.final_observation);
  io.Bool(o.idle);
}
template <class IO>
void Fields(IO& io, msg::CodeLane& c) {
  io.Raw(c.episode);
  io.Raw(c.step);
  io.Raw(c.lane);
  io.Raw(c.code);
  io.Raw(c.bits);
  io.Bool(c.final_observation);
}
template <class IO>
void Fields(IO& io, msg::DeliveredLane& d) {
  io.Raw(d.episode);
  io.Raw(d.step);
  io.Raw(d.lane);
  io.Raw(d.code);
  io.Raw(d.bits);
  io.Raw(d.flipped);
  io.Bool(d.erased);
  io.Bool(d.truncated);
  io.Bool(d.final_observation);
}
template <class IO>
void Fields(IO& io, msg::ActionLane& a) {
  io.Raw(a.episode);
  io.Raw(a.step);
  io.Raw(a.lane);
  io.Raw(a.action);
}
template <class IO>
void Fields(IO& io, msg::StepResultLane& r) {
  io.Raw(r.reward);
  io.Raw(r.episode_return);
  io.Raw(r.episode);
  io.Raw(r.step);
  io.Raw(r.lane);
  io.Bool(r.terminated);
  io.Bool(r.truncated);
  io.Bool(r.stuck);
  io.Bool(r.done);
}

// A sample with the storage of its sequence (the reader fills both; the writer reads `sample`).
template <class Sample, class Element>
struct Owned {
  Sample sample{};
  std::vector<Element> elements;
  std::vector<std::uint16_t> budgets;  // a second sequence: DeliveredBatch.sender_budgets
};

inline constexpr auto kElementFields = [](auto& io, auto& e) { Fields(io, e); };
inline constexpr auto kU16Field = [](auto& io, std::uint16_t& v) { io.Raw(v); };
inline constexpr auto kU8Field = [](auto& io, std::uint8_t& v) { io.Raw(v); };

template <class IO>
void Fields(IO& io, Owned<msg::ObservationBatch, msg::ObservationLane>& o) {
  msg::ObservationBatch& b = o.sample;
  io.Raw(b.run_id);
  io.Raw(b.agent_id);
  io.Raw(b.phase_index);
  io.Raw(b.tick);
  io.Seq(b.lanes, o.elements, msg::kMaxLaneEntries, kElementFields);
}
template <class IO>
void Fields(IO& io, Owned<msg::CodeBatch, msg::CodeLane>& o) {
  msg::CodeBatch& b = o.sample;
  io.Raw(b.run_id);
  io.Raw(b.agent_id);
  io.Raw(b.phase_index);
  io.Raw(b.tick);
  io.Seq(b.lanes, o.elements, msg::kMaxLaneEntries, kElementFields);
}
template <class IO>
void Fields(IO& io, Owned<msg::DeliveredBatch, msg::DeliveredLane>& o) {
  msg::DeliveredBatch& b = o.sample;
  io.Raw(b.run_id);
  io.Raw(b.agent_id);
  io.Raw(b.sender_id);
  io.Raw(b.phase_index);
  io.Raw(b.tick);
  io.Raw(b.budget);
  io.Raw(b.settings_version);
  io.Seq(b.lanes, o.elements, msg::kMaxLaneEntries, kElementFields);
  io.Seq(b.sender_budgets, o.budgets, msg::kMaxAgents, kU16Field);
}
template <class IO>
void Fields(IO& io, Owned<msg::ActionBatch, msg::ActionLane>& o) {
  msg::ActionBatch& b = o.sample;
  io.Raw(b.run_id);
  io.Raw(b.agent_id);
  io.Raw(b.phase_index);
  io.Raw(b.tick);
  io.Seq(b.lanes, o.elements, msg::kMaxLanes, kElementFields);
}
template <class IO>
void Fields(IO& io, Owned<msg::StepResultBatch, msg::StepResultLane>& o) {
  msg::StepResultBatch& b = o.sample;
  io.Raw(b.run_id);
  io.Raw(b.phase_index);
  io.Raw(b.tick);
  io.Raw(b.episodes_finished);
  io.Seq(b.lanes, o.elements, msg::kMaxLanes, kElementFields);
}
template <class IO>
void Fields(IO& io, Owned<msg::Codebook, std::uint16_t>& o) {
  msg::Codebook& m = o.sample;
  io.Raw(m.run_id);
  io.Raw(m.agent_id);
  io.Enum(m.scheme);
  io.Raw(m.bits);
  io.Raw(m.version);
  io.Raw(m.grid);
  io.Raw(m.goal);
  io.Seq(m.codes, o.elements, msg::kMaxCells, kU16Field);
}
template <class IO>
void Fields(IO& io, Owned<msg::PhaseControl, std::uint8_t>& o) {
  msg::PhaseControl& c = o.sample;
  io.Raw(c.run_id);
  io.Raw(c.phase_index);
  io.Enum(c.kind);
  io.Enum(c.scheme);
  io.Raw(c.bits);
  io.Raw(c.episodes);
  io.Raw(c.lanes);
  io.Raw(c.seed);
  io.Raw(c.purpose);
  io.Chars(c.config);
  io.Raw(c.first_tick);
  io.Raw(c.checkpoint_every);
  io.Seq(c.widths, o.elements, msg::kMaxAgents, kU8Field);
}
template <class IO>
void Fields(IO& io, Owned<msg::ChannelSettings, std::uint16_t>& o) {
  msg::ChannelSettings& s = o.sample;
  io.Raw(s.run_id);
  io.Raw(s.version);
  io.Raw(s.budget);
  io.Raw(s.erasure);
  io.Raw(s.flip);
  io.Raw(s.request_id);
  io.Seq(s.sender_budgets, o.elements, msg::kMaxAgents, kU16Field);
}
template <class IO>
void Fields(IO& io, Owned<msg::ChannelStats, std::uint16_t>& o) {
  msg::ChannelStats& s = o.sample;
  io.Raw(s.run_id);
  io.Raw(s.phase_index);
  io.Raw(s.tick);
  io.Raw(s.settings_version);
  io.Raw(s.settings_tick);
  io.Raw(s.budget);
  io.Raw(s.erasure);
  io.Raw(s.flip);
  io.Raw(s.messages);
  io.Raw(s.bits);
  io.Raw(s.truncated);
  io.Raw(s.erased);
  io.Raw(s.flipped_bits);
  io.Raw(s.messages_per_s);
  io.Raw(s.bits_per_s);
  io.Raw(s.truncated_per_s);
  io.Raw(s.erased_per_s);
  io.Raw(s.flipped_bits_per_s);
  io.Raw(s.settings_request_id);
  io.Seq(s.sender_budgets, o.elements, msg::kMaxAgents, kU16Field);
}
template <class IO>
void Fields(IO& io, msg::ProcessStatus& s) {
  io.Chars(s.name);
  io.Enum(s.role);
  io.Raw(s.agent_id);
  io.Raw(s.pid);
  io.Raw(s.run_id);
  io.Raw(s.phase_index);
  io.Enum(s.kind);
  io.Raw(s.episode);
  io.Raw(s.ticks_per_s);
  io.Enum(s.state);
  io.Chars(s.detail);
  io.Raw(s.incarnation);
  io.Raw(s.control_index);
  io.Raw(s.has_checkpoint);
  io.Raw(s.checkpoint_purpose);
  io.Raw(s.checkpoint_tick);
  io.Raw(s.bits);
  io.Raw(s.drops);
}
template <class IO>
void Fields(IO& io, msg::Progress& s) {
  io.Raw(s.run_id);
  io.Raw(s.phase_index);
  io.Enum(s.kind);
  io.Enum(s.scheme);
  io.Raw(s.bits);
  io.Raw(s.episodes);
  io.Raw(s.episodes_done);
  io.Raw(s.tick);
  io.Raw(s.lane_steps);
  io.Raw(s.window_s);
  io.Raw(s.window_episodes);
  io.Raw(s.window_mean_return);
  io.Raw(s.lane_steps_per_s);
}
template <class IO>
void Fields(IO& io, msg::Result& s) {
  io.Raw(s.run_id);
  io.Enum(s.scheme);
  io.Raw(s.bits);
  io.Raw(s.objective);
  io.Raw(s.optimum);
  io.Raw(s.normalized);
  io.Bool(s.is_run_result);
}

// PhaseSummary and QTable carry unbounded sequences: the fuzz input gives them at most
// kUnboundedElements elements (1 MB of doubles, so that an execution stays fast). The contexts
// built in wire_fuzz.cc never expect more, so a longer length is one that the validator must
// refuse before reading.
inline constexpr std::uint32_t kUnboundedElements = 1u << 17;
inline constexpr auto kDoubleField = [](auto& io, double& v) { io.Raw(v); };

template <class IO>
void Fields(IO& io, Owned<msg::PhaseSummary, double>& o) {
  msg::PhaseSummary& m = o.sample;
  io.Raw(m.run_id);
  io.Raw(m.phase_index);
  io.Raw(m.ticks);
  io.Raw(m.lane_steps);
  io.Raw(m.episodes);
  io.Raw(m.stuck_episodes);
  io.Raw(m.truncated_episodes);
  io.Raw(m.visit_tail_fraction);
  io.Raw(m.agents);
  io.Raw(m.cells);
  io.Seq(m.visits, o.elements, kUnboundedElements, kDoubleField);
}

// A QTable has two sequences: `visits` is stored beside the sample.
struct OwnedQTable {
  msg::QTable sample{};
  std::vector<double> q, visits;
};
template <class IO>
void Fields(IO& io, OwnedQTable& o) {
  msg::QTable& t = o.sample;
  io.Raw(t.run_id);
  io.Raw(t.phase_index);
  io.Raw(t.agent_id);
  io.Enum(t.scheme);
  io.Raw(t.bits);
  io.Raw(t.num_states);
  io.Raw(t.num_actions);
  io.Raw(t.received_codes);
  io.Seq(t.q, o.q, kUnboundedElements, kDoubleField);
  io.Seq(t.visits, o.visits, kUnboundedElements, kDoubleField);
}

// --- the contexts --------------------------------------------------------------------------------

// Bits of ContextBytes::match.
inline constexpr std::uint8_t kMatchRun = 1, kMatchPhase = 2, kMatchTick = 4, kMatchAgent = 8,
                              kMatchScheme = 16, kMatchBits = 32, kMatchGrid = 64;

// The raw context fields; MakeStepContext and friends map them into their valid ranges.
struct ContextBytes {
  std::uint8_t match = 0;
  std::uint64_t run_id = 0;
  std::uint32_t phase_index = 0;
  std::uint8_t agent_id = 0;     // % 3: 0 (any) or 1..2
  std::uint16_t lanes = 0;       // 1 + lanes % 4096
  std::uint8_t grid = 0;         // 2 + grid % 63: cells = N * N
  std::uint32_t episodes = 0;    // K (0: not checked)
  std::uint8_t max_bits = 16;    // % 17
  std::uint8_t max_budget = 30;  // % 31
  std::uint64_t first_tick = 0;
  std::uint8_t ahead = 0;     // 255: any tick; else first..first + ahead
  std::uint32_t version = 0;  // codebook and settings versions held
  std::uint8_t scheme = 0;    // % 6
  std::uint8_t bits = 0;      // % 17: the phase's B (codebooks)
  std::uint16_t goal = 0;     // 1 + goal % cells
  std::uint8_t flags = 0;     // bit 0: PhaseControlContext.have_phase; bits 1-2: the team of
                              // the channel's and the phase control's contexts (0: any, else
                              // 1 + value: 2..4 agents)
};

// ChannelSettingsContext / ChannelStatsContext.agents from the flags.
inline int TeamOf(const ContextBytes& c) {
  const int v = (c.flags >> 1) & 3;
  return v == 0 ? 0 : 1 + v;
}

template <class IO>
void Fields(IO& io, ContextBytes& c) {
  io.Raw(c.match);
  io.Raw(c.run_id);
  io.Raw(c.phase_index);
  io.Raw(c.agent_id);
  io.Raw(c.lanes);
  io.Raw(c.grid);
  io.Raw(c.episodes);
  io.Raw(c.max_bits);
  io.Raw(c.max_budget);
  io.Raw(c.first_tick);
  io.Raw(c.ahead);
  io.Raw(c.version);
  io.Raw(c.scheme);
  io.Raw(c.bits);
  io.Raw(c.goal);
  io.Raw(c.flags);
}

inline int GridOf(const ContextBytes& c) { return 2 + c.grid % 63; }

// A batch's header fields, for the match bits.
struct Header {
  std::uint64_t run_id = 0;
  std::uint32_t phase_index = 0;
  std::uint64_t tick = 0;
  int agent_id = 0;
};

inline dds::StepContext MakeStepContext(const ContextBytes& c, const Header& h) {
  dds::StepContext ctx;
  ctx.run_id = c.match & kMatchRun ? h.run_id : c.run_id;
  ctx.phase_index = c.match & kMatchPhase ? h.phase_index : c.phase_index;
  ctx.agent_id = c.match & kMatchAgent ? h.agent_id : c.agent_id % 3;
  ctx.agent_id = std::clamp(ctx.agent_id, 0, ctx.agents);
  ctx.lanes = 1 + c.lanes % msg::kMaxLanes;
  ctx.cells = GridOf(c) * GridOf(c);
  ctx.episodes = c.episodes;
  ctx.max_bits = c.max_bits % 17;
  ctx.max_budget = c.max_budget % 31;
  const std::uint64_t first = c.match & kMatchTick ? h.tick : c.first_tick;
  ctx.ticks = c.ahead == 255 ? dds::TickWindow::Any() : dds::TickWindow::From(first, c.ahead);
  return ctx;
}

}  // namespace saic::fuzz

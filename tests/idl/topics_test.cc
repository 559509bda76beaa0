// Every type of idl/saic_topics.idl, covered: the test reads the IDL itself and fails when a
// struct, a member, an enum or an enumerator has no coverage here. Each topic type is filled
// with distinctive values in every field (nested lanes and strings at their bounds included),
// written and read back through Cyclone DDS (an in-process writer and reader: the sample goes
// through Cyclone's serializer and deserializer), and compared field by field; every enumerator
// of every enum travels, one past the last is refused; the Scheme enum mirrors saic::Scheme.
// Domains SAIC_DOMAIN_IDL_TOPICS and SAIC_DOMAIN_IDL_ENUMS (tests/domains.cmake).
#include "saic/dds/topics.h"

#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/q_protocol.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "saic/dds/dds.h"
#include "saic/dds/types.h"
#include "saic/experiment.h"

namespace sd = saic::dds;
namespace msg = saic::msg;

namespace {

constexpr dds_domainid_t kDomainTopics = SAIC_DOMAIN_IDL_TOPICS;
constexpr dds_domainid_t kDomainEnums = SAIC_DOMAIN_IDL_ENUMS;

// --- the IDL, as written ----------------------------------------------------------------------

struct Idl {
  struct Struct {
    std::string name;
    bool nested = false;
    std::vector<std::string> members;  // in declaration order
  };
  std::vector<Struct> structs;
  std::map<std::string, std::vector<std::string>> enums;  // enumerators in order
  std::map<std::string, long> constants;
};

// Reads the IDL's structs (with their members and whether they are @nested), enums and
// integer constants. The file has no nested braces inside a struct or enum body.
Idl ParseIdl(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::stringstream text;
  text << in.rdbuf();
  const std::string idl = std::regex_replace(text.str(), std::regex("//[^\n]*"), "");
  Idl out;
  const std::regex body_re(R"(((?:@\w+\s*)*)(struct|enum)\s+(\w+)\s*\{([^}]*)\})");
  for (std::sregex_iterator it(idl.begin(), idl.end(), body_re), end; it != end; ++it) {
    const std::string annotations = (*it)[1], kind = (*it)[2], name = (*it)[3], body = (*it)[4];
    std::vector<std::string> items;
    const std::regex last_word(R"((\w+)\s*(\[[^\]]*\]\s*)*$)");
    std::stringstream parts(body);
    for (std::string item; std::getline(parts, item, kind == "struct" ? ';' : ',');) {
      std::smatch m;
      if (std::regex_search(item, m, last_word)) items.push_back(m[1]);
    }
    if (kind == "struct")
      out.structs.push_back({name, annotations.find("@nested") != std::string::npos, items});
    else
      out.enums[name] = items;
  }
  const std::regex const_re(R"(const\s+[\w ]+\s+(\w+)\s*=\s*(\d+)\s*;)");
  for (std::sregex_iterator it(idl.begin(), idl.end(), const_re), end; it != end; ++it)
    out.constants[(*it)[1]] = std::stol((*it)[2]);
  return out;
}

const Idl& TheIdl() {
  static const Idl idl = ParseIdl(SAIC_TOPICS_IDL);
  return idl;
}

// --- every field of every type, by name, in the IDL's order -----------------------------------

// v(name, field) for each member; each list is one expression (comma operators) so that it
// reads like the IDL's member list.
#define F(field) v(#field, s.field)

template <class V>
void Fields(msg::ObservationLane& s, V& v) {
  F(reward), F(episode), F(step), F(lane), F(cell), F(pending), F(terminated), F(truncated),
      F(stuck), F(final_observation), F(idle);
}
template <class V>
void Fields(msg::ObservationBatch& s, V& v) {
  F(run_id), F(agent_id), F(phase_index), F(tick), F(lanes);
}
template <class V>
void Fields(msg::CodeLane& s, V& v) {
  F(episode), F(step), F(lane), F(code), F(bits), F(final_observation);
}
template <class V>
void Fields(msg::CodeBatch& s, V& v) {
  F(run_id), F(agent_id), F(phase_index), F(tick), F(lanes);
}
template <class V>
void Fields(msg::DeliveredLane& s, V& v) {
  F(episode), F(step), F(lane), F(code), F(bits), F(flipped), F(erased), F(truncated),
      F(final_observation);
}
template <class V>
void Fields(msg::DeliveredBatch& s, V& v) {
  F(run_id), F(agent_id), F(sender_id), F(phase_index), F(tick), F(budget), F(settings_version),
      F(lanes), F(sender_budgets);
}
template <class V>
void Fields(msg::ActionLane& s, V& v) {
  F(episode), F(step), F(lane), F(action);
}
template <class V>
void Fields(msg::ActionBatch& s, V& v) {
  F(run_id), F(agent_id), F(phase_index), F(tick), F(lanes);
}
template <class V>
void Fields(msg::StepResultLane& s, V& v) {
  F(reward), F(episode_return), F(episode), F(step), F(lane), F(terminated), F(truncated), F(stuck),
      F(done);
}
template <class V>
void Fields(msg::StepResultBatch& s, V& v) {
  F(run_id), F(phase_index), F(tick), F(episodes_finished), F(lanes);
}
template <class V>
void Fields(msg::PhaseControl& s, V& v) {
  F(run_id), F(phase_index), F(kind), F(scheme), F(bits), F(episodes), F(lanes), F(seed),
      F(purpose), F(config), F(first_tick), F(checkpoint_every), F(widths);
}
template <class V>
void Fields(msg::Codebook& s, V& v) {
  F(run_id), F(agent_id), F(scheme), F(bits), F(version), F(grid), F(goal), F(codes);
}
template <class V>
void Fields(msg::ChannelSettings& s, V& v) {
  F(run_id), F(version), F(budget), F(erasure), F(flip), F(request_id), F(sender_budgets);
}
template <class V>
void Fields(msg::ChannelStats& s, V& v) {
  F(run_id), F(phase_index), F(tick), F(settings_version), F(settings_tick), F(budget), F(erasure),
      F(flip), F(messages), F(bits), F(truncated), F(erased), F(flipped_bits), F(messages_per_s),
      F(bits_per_s), F(truncated_per_s), F(erased_per_s), F(flipped_bits_per_s),
      F(settings_request_id), F(sender_budgets);
}
template <class V>
void Fields(msg::ProcessStatus& s, V& v) {
  F(name), F(role), F(agent_id), F(pid), F(run_id), F(phase_index), F(kind), F(episode),
      F(ticks_per_s), F(state), F(detail), F(incarnation), F(control_index), F(has_checkpoint),
      F(checkpoint_purpose), F(checkpoint_tick), F(bits), F(drops);
}
template <class V>
void Fields(msg::PhaseSummary& s, V& v) {
  F(run_id), F(phase_index), F(ticks), F(lane_steps), F(episodes), F(stuck_episodes),
      F(truncated_episodes), F(visit_tail_fraction), F(agents), F(cells), F(visits);
}
template <class V>
void Fields(msg::QTable& s, V& v) {
  F(run_id), F(phase_index), F(agent_id), F(scheme), F(bits), F(num_states), F(num_actions),
      F(received_codes), F(q), F(visits);
}
template <class V>
void Fields(msg::Progress& s, V& v) {
  F(run_id), F(phase_index), F(kind), F(scheme), F(bits), F(episodes), F(episodes_done), F(tick),
      F(lane_steps), F(window_s), F(window_episodes), F(window_mean_return), F(lane_steps_per_s);
}
template <class V>
void Fields(msg::Result& s, V& v) {
  F(run_id), F(scheme), F(bits), F(objective), F(optimum), F(normalized), F(is_run_result);
}

#undef F

// The IDL's name of each enum type.
std::string EnumName(msg::PhaseKind) { return "PhaseKind"; }
std::string EnumName(msg::Scheme) { return "Scheme"; }
std::string EnumName(msg::Role) { return "Role"; }
std::string EnumName(msg::ProcessState) { return "ProcessState"; }

template <class T>
concept Sequence = requires(T t) {
  t._buffer;
  t._length;
  t._maximum;
  t._release;
};
template <class T>
constexpr bool kCharArray =
    std::conjunction_v<std::is_array<T>, std::is_same<std::remove_extent_t<T>, char>>;

// Records the member names of one struct (not of the structs in its sequences).
struct NameCollector {
  std::vector<std::string> names;
  template <class T>
  void operator()(const char* name, T&) {
    names.emplace_back(name);
  }
};

template <class T>
std::vector<std::string> FieldNames() {
  T sample{};
  NameCollector c;
  Fields(sample, c);
  return c.names;
}

// Fills every field with a value no other field of the sample has: integers with their top bits
// set (a narrowed or byte-swapped field shows), doubles that are not short binary fractions,
// strings at their bound, sequences of several entries. `round` 0 and 1 give every bool and
// enum both values or two different ones, and sequences of 3 and 1 entries.
struct Filler {
  explicit Filler(int r = 0) : round(r) {}
  int round;
  int k = 0;                                   // fields filled so far
  std::vector<std::shared_ptr<void>> storage;  // the sequences' buffers

  template <class T>
  void operator()(const char* name, T& field) {
    ++k;
    if constexpr (std::is_same_v<T, bool>) {
      field = (k + round) % 2 == 1;
    } else if constexpr (std::is_enum_v<T>) {
      const auto count = static_cast<int>(TheIdl().enums.at(EnumName(field)).size());
      field = static_cast<T>((k + round) % count);
    } else if constexpr (std::is_floating_point_v<T>) {
      field = (round == 0 ? 1.0 : -1.0) * (k + 1) / 3.0;
    } else if constexpr (std::is_integral_v<T>) {
      static_assert(std::is_unsigned_v<T>, "the IDL's integers are unsigned");
      constexpr std::uint64_t kTop = 0xf0e1d2c3b4a59687ULL;
      const auto pattern = static_cast<T>(kTop >> (64 - 8 * sizeof(T)));
      field = static_cast<T>(pattern ^ static_cast<T>((k << 1) | round));
    } else if constexpr (kCharArray<T>) {
      std::string text = std::string(name) + "." + std::to_string(k) + "." + std::to_string(round);
      while (text.size() < sizeof(T) - 1) text += static_cast<char>('a' + text.size() % 26);
      std::copy_n(text.begin(), sizeof(T) - 1, field);
      field[sizeof(T) - 1] = '\0';
    } else if constexpr (Sequence<T>) {
      using E = std::remove_pointer_t<decltype(field._buffer)>;
      const std::size_t n = round == 0 ? 3 : 1;
      auto buffer = std::make_shared<std::vector<E>>(n);
      storage.push_back(buffer);
      for (E& e : *buffer) {
        if constexpr (std::is_class_v<E>)
          Fields(e, *this);
        else
          (*this)(name, e);
      }
      sd::Borrow(field, *buffer);
    } else if constexpr (std::is_array_v<T>) {  // a fixed array of integers (drops)
      for (auto& e : field) (*this)(name, e);
    } else {
      static_assert(sizeof(T) == 0, "a field type the test does not fill");
    }
  }
};

// Writes every field down as text (doubles exactly, in hex), nested entries as name[i].field.
struct Recorder {
  std::vector<std::pair<std::string, std::string>> values;
  std::string prefix;

  template <class T>
  void operator()(const char* name, T& field) {
    const std::string path = prefix + name;
    std::ostringstream os;
    if constexpr (std::is_same_v<T, bool>) {
      os << (field ? "true" : "false");
    } else if constexpr (std::is_enum_v<T>) {
      os << EnumName(field) << "(" << static_cast<long>(field) << ")";
    } else if constexpr (std::is_floating_point_v<T>) {
      os << std::hexfloat << field;
    } else if constexpr (std::is_integral_v<T>) {
      os << static_cast<std::uint64_t>(field);
    } else if constexpr (kCharArray<T>) {
      os << '"' << std::string(field, strnlen(field, sizeof(T))) << '"';
    } else if constexpr (Sequence<T>) {
      using E = std::remove_pointer_t<decltype(field._buffer)>;
      values.emplace_back(path + "._length", std::to_string(field._length));
      const std::string outer = prefix;
      for (std::uint32_t i = 0; i < field._length; ++i) {
        prefix = path + "[" + std::to_string(i) + "].";
        if constexpr (std::is_class_v<E>) {
          Fields(field._buffer[i], *this);
        } else {
          prefix = outer;
          (*this)((std::string(name) + "[" + std::to_string(i) + "]").c_str(), field._buffer[i]);
        }
      }
      prefix = outer;
      return;
    } else if constexpr (std::is_array_v<T>) {
      for (std::size_t i = 0; i < std::extent_v<T>; ++i)
        (*this)((std::string(name) + "[" + std::to_string(i) + "]").c_str(), field[i]);
      return;
    }
    values.emplace_back(path, os.str());
  }
};

template <class T>
std::vector<std::pair<std::string, std::string>> Record(const T& sample) {
  T copy = sample;  // a shallow copy: Fields takes a mutable reference, the recorder only reads
  Recorder r;
  Fields(copy, r);
  return r.values;
}

// Writes `sample` through Cyclone and returns what a reader of the same participant took.
template <class T>
bool WriteAndTake(const sd::Participant& participant, const T& sample, sd::Samples<T>& got) {
  auto topic = sd::MakeTopic<T>(participant);
  const sd::Qos qos = sd::TopicSpec<T>::qos();
  sd::Writer<T> writer(participant, topic, qos);
  sd::Reader<T> reader(participant, topic, qos);
  if (!writer.WaitForReaders(1, DDS_SECS(10))) return false;
  writer.Write(sample);
  sd::WaitSet waitset(participant);
  waitset.Attach(reader.condition(), 1);
  for (int tries = 0; tries < 100; ++tries) {
    if (reader.Take(got) > 0) return got.valid(0);
    waitset.Wait(DDS_MSECS(100));
  }
  return false;
}

// One struct of the IDL as this test covers it.
struct Covered {
  std::string name;
  bool topic;  // a topic type (else a nested lane struct)
  std::vector<std::string> (*field_names)();
  void (*round_trip)(const sd::Participant&);  // topic types only
};

template <class T>
void RoundTrip(const sd::Participant& participant) {
  for (int round : {0, 1}) {
    SCOPED_TRACE("round " + std::to_string(round));
    T sample{};
    Filler fill(round);
    Fields(sample, fill);
    sd::Samples<T> got(1);
    ASSERT_TRUE(WriteAndTake(participant, sample, got)) << "nothing came back";
    const auto want = Record(sample), back = Record(got[0]);
    ASSERT_EQ(back.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(back[i].first, want[i].first);
      EXPECT_EQ(back[i].second, want[i].second) << want[i].first;
    }
  }
}

template <class T>
Covered Topic(const char* name) {
  return {name, true, &FieldNames<T>, &RoundTrip<T>};
}
template <class T>
Covered Nested(const char* name) {
  return {name, false, &FieldNames<T>, nullptr};
}

const std::vector<Covered>& CoveredStructs() {
  static const std::vector<Covered> covered = {
      Nested<msg::ObservationLane>("ObservationLane"),
      Topic<msg::ObservationBatch>("ObservationBatch"),
      Nested<msg::CodeLane>("CodeLane"),
      Topic<msg::CodeBatch>("CodeBatch"),
      Nested<msg::DeliveredLane>("DeliveredLane"),
      Topic<msg::DeliveredBatch>("DeliveredBatch"),
      Nested<msg::ActionLane>("ActionLane"),
      Topic<msg::ActionBatch>("ActionBatch"),
      Nested<msg::StepResultLane>("StepResultLane"),
      Topic<msg::StepResultBatch>("StepResultBatch"),
      Topic<msg::PhaseControl>("PhaseControl"),
      Topic<msg::Codebook>("Codebook"),
      Topic<msg::ChannelSettings>("ChannelSettings"),
      Topic<msg::ChannelStats>("ChannelStats"),
      Topic<msg::ProcessStatus>("ProcessStatus"),
      Topic<msg::PhaseSummary>("PhaseSummary"),
      Topic<msg::QTable>("QTable"),
      Topic<msg::Progress>("Progress"),
      Topic<msg::Result>("Result"),
  };
  return covered;
}

// --- coverage of the IDL ----------------------------------------------------------------------

TEST(TopicTypes, EveryStructAndMemberOfTheIdlIsCovered) {
  const Idl& idl = TheIdl();
  ASSERT_FALSE(idl.structs.empty());
  std::vector<std::string> in_idl, covered;
  for (const Idl::Struct& s : idl.structs) in_idl.push_back(s.name);
  for (const Covered& c : CoveredStructs()) covered.push_back(c.name);
  EXPECT_EQ(covered, in_idl) << "a struct of the IDL this test does not cover, or one gone";
  for (const Idl::Struct& s : idl.structs) {
    const auto c = std::find_if(CoveredStructs().begin(), CoveredStructs().end(),
                                [&](const Covered& x) { return x.name == s.name; });
    if (c == CoveredStructs().end()) continue;
    EXPECT_EQ(c->field_names(), s.members) << s.name << ": the members this test fills and checks";
    // A topic type is every struct not @nested.
    EXPECT_EQ(c->topic, !s.nested) << s.name;
  }
}

TEST(TopicTypes, EveryEnumOfTheIdlIsCovered) {
  std::vector<std::string> names;
  for (const auto& [name, enumerators] : TheIdl().enums) {
    names.push_back(name);
    EXPECT_GE(enumerators.size(), 2u) << name;
  }
  // Those EnumName() knows (the fields of these types are filled and checked by value).
  EXPECT_EQ(names, (std::vector<std::string>{"PhaseKind", "ProcessState", "Role", "Scheme"}));
}

TEST(TopicTypes, ConstantsAreTheGeneratedOnes) {
  const auto& c = TheIdl().constants;
  ASSERT_EQ(c.size(), 5u);
  EXPECT_EQ(c.at("MAX_LANES"), msg::kMaxLanes);
  EXPECT_EQ(c.at("DROP_REASONS"), msg::kDropReasons);
  EXPECT_EQ(c.at("MAX_LANE_ENTRIES"), msg::kMaxLaneEntries);
  EXPECT_EQ(c.at("MAX_CELLS"), msg::kMaxCells);
  EXPECT_EQ(c.at("MAX_AGENTS"), msg::kMaxAgents);
  EXPECT_EQ(msg::kMaxAgents, saic::kMaxAgents);  // the core's team bound
}

// msg::Scheme is saic::Scheme on the wire: the same schemes in the same order.
TEST(TopicTypes, SchemeMirrorsTheCoresScheme) {
  struct Row {
    saic::Scheme core;
    msg::Scheme wire;
    const char* idl_name;
  };
  const std::vector<Row> rows = {
      {saic::Scheme::kCentralized, saic_msg_SCHEME_CENTRALIZED, "SCHEME_CENTRALIZED"},
      {saic::Scheme::kSaic, saic_msg_SCHEME_SAIC, "SCHEME_SAIC"},
      {saic::Scheme::kCic, saic_msg_SCHEME_CIC, "SCHEME_CIC"},
      {saic::Scheme::kNoComm, saic_msg_SCHEME_NOCOMM, "SCHEME_NOCOMM"},
      {saic::Scheme::kPac, saic_msg_SCHEME_PAC, "SCHEME_PAC"},
      {saic::Scheme::kFullInformation, saic_msg_SCHEME_FULL_INFORMATION, "SCHEME_FULL_INFORMATION"},
  };
  const std::vector<std::string>& idl = TheIdl().enums.at("Scheme");
  ASSERT_EQ(rows.size(), saic::kAllSchemes.size()) << "a core scheme without a row here";
  ASSERT_EQ(idl.size(), rows.size()) << "the IDL and the core have different schemes";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(saic::kAllSchemes[i], rows[i].core);
    EXPECT_EQ(static_cast<int>(rows[i].core), static_cast<int>(rows[i].wire)) << idl[i];
    EXPECT_EQ(idl[i], rows[i].idl_name);
  }
}

// --- through Cyclone --------------------------------------------------------------------------

TEST(TopicTypes, EveryFieldOfEveryTopicTypeSurvivesCyclone) {
  sd::Participant participant(kDomainTopics);
  int topics = 0;
  for (const Covered& c : CoveredStructs()) {
    if (!c.topic) continue;
    SCOPED_TRACE(c.name);
    c.round_trip(participant);
    ++topics;
  }
  EXPECT_EQ(topics, 14);
}

// Every enumerator the IDL declares travels; one past the last is refused by Cyclone's
// serializer, so the generated type knows exactly the IDL's enumerators. The refusal is asked of
// the serializer itself (dds_stream_write over the type's ops, what dds_write runs): when it
// refuses inside dds_write, Cyclone 0.10.2 leaks the sample's buffer
// (serdata_default_from_sample_cdr_common returns without freeing it), which LeakSanitizer
// rightly reports.
template <class T, class E>
void EnumeratorsTravel(const sd::Participant& participant, E T::*field) {
  const int count = static_cast<int>(TheIdl().enums.at(EnumName(E{})).size());
  SCOPED_TRACE(EnumName(E{}));
  T base{};
  Filler fill;
  Fields(base, fill);
  for (int v = 0; v < count; ++v) {
    T sample = base;
    sample.*field = static_cast<E>(v);
    sd::Samples<T> got(1);
    ASSERT_TRUE(WriteAndTake(participant, sample, got)) << "value " << v;
    EXPECT_EQ(static_cast<int>(got[0].*field), v);
  }
  // The value is stored through its bytes: casting it would be undefined once an enum's range
  // of values ends at its last enumerator.
  T beyond = base;
  static_assert(sizeof(E) == sizeof(int));
  std::memcpy(&(beyond.*field), &count, sizeof(int));
  const auto serializes = [](const T& sample) {
    dds_ostream_t os;
    dds_ostream_init(&os, 0, CDR_ENC_VERSION_2);
    const uint32_t* end = dds_stream_write(&os, reinterpret_cast<const char*>(&sample),
                                           sd::TypeSupport<T>::descriptor()->m_ops);
    dds_ostream_fini(&os);
    return end != nullptr;
  };
  EXPECT_TRUE(serializes(base));
  EXPECT_FALSE(serializes(beyond)) << "value " << count << " was serialized";
}

TEST(TopicTypes, EveryEnumeratorSurvivesCycloneAndOneMoreIsRefused) {
  sd::Participant participant(kDomainEnums);
  EnumeratorsTravel(participant, &msg::PhaseControl::kind);
  EnumeratorsTravel(participant, &msg::PhaseControl::scheme);
  EnumeratorsTravel(participant, &msg::ProcessStatus::role);
  EnumeratorsTravel(participant, &msg::ProcessStatus::state);
  EnumeratorsTravel(participant, &msg::Progress::kind);
  EnumeratorsTravel(participant, &msg::Result::scheme);
}

}  // namespace

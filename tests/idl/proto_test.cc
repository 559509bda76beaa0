// Every message type of the .proto files in idl/ (configs, artifacts, checkpoints) round trips:
// filled through reflection with a distinctive value in every field (negative and high-bit
// integers, doubles that are not short binary fractions, non-ASCII strings, three entries per
// repeated field, each member of a oneof in turn), it comes back equal from binary protobuf,
// from the proto3 JSON mapping the files layer writes beside it, and from text format (the
// configs' format). A .proto file in idl/ that this test does not load fails it; a new message
// or field in a loaded file is covered without a change here.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "artifacts.pb.h"
#include "checkpoint.pb.h"
#include "config.pb.h"

namespace gp = google::protobuf;

namespace {

// The files this test loads, one message of each.
std::vector<const gp::FileDescriptor*> ProtoFiles() {
  return {saic::pb::ExperimentConfig::descriptor()->file(),
          saic::pb::Codebook::descriptor()->file(), saic::pb::Checkpoint::descriptor()->file()};
}

void AddMessages(const gp::Descriptor* d, std::vector<std::string>& out) {
  out.push_back(d->full_name());
  for (int i = 0; i < d->nested_type_count(); ++i) AddMessages(d->nested_type(i), out);
}

// Every message type of those files, nested ones included.
std::vector<std::string> AllMessages() {
  std::vector<std::string> out;
  for (const gp::FileDescriptor* f : ProtoFiles())
    for (int i = 0; i < f->message_type_count(); ++i) AddMessages(f->message_type(i), out);
  return out;
}

// The member of a real oneof to fill in `variant`; every other member stays unset.
bool Chosen(const gp::FieldDescriptor* f, int variant) {
  const gp::OneofDescriptor* o = f->real_containing_oneof();
  return o == nullptr || f->index_in_oneof() == variant % o->field_count();
}

class Filler {
 public:
  explicit Filler(int variant) : variant_(variant) {}

  void Fill(gp::Message& m) {
    const gp::Descriptor* d = m.GetDescriptor();
    const gp::Reflection* r = m.GetReflection();
    for (int i = 0; i < d->field_count(); ++i) {
      const gp::FieldDescriptor* f = d->field(i);
      if (!Chosen(f, variant_)) continue;
      for (int n = 0; n < (f->is_repeated() ? 3 : 1); ++n) Set(m, r, f);
    }
  }

 private:
  // Sets (or, for a repeated field, adds) one distinctive value.
  void Set(gp::Message& m, const gp::Reflection* r, const gp::FieldDescriptor* f) {
    const int k = ++k_;
    const bool rep = f->is_repeated();
    switch (f->cpp_type()) {
      case gp::FieldDescriptor::CPPTYPE_INT32: {
        const auto v = static_cast<std::int32_t>(-1000003 * k);
        rep ? r->AddInt32(&m, f, v) : r->SetInt32(&m, f, v);
        break;
      }
      case gp::FieldDescriptor::CPPTYPE_INT64: {
        const std::int64_t v = -0x123456789LL * k;
        rep ? r->AddInt64(&m, f, v) : r->SetInt64(&m, f, v);
        break;
      }
      case gp::FieldDescriptor::CPPTYPE_UINT32: {
        const std::uint32_t v = 0xf0000000u + static_cast<std::uint32_t>(k);
        rep ? r->AddUInt32(&m, f, v) : r->SetUInt32(&m, f, v);
        break;
      }
      case gp::FieldDescriptor::CPPTYPE_UINT64: {
        const std::uint64_t v = 0xf0e1d2c3b4a50000ULL + static_cast<std::uint64_t>(k);
        rep ? r->AddUInt64(&m, f, v) : r->SetUInt64(&m, f, v);
        break;
      }
      case gp::FieldDescriptor::CPPTYPE_DOUBLE: {
        const double v = (k % 2 == 0 ? -1.0 : 1.0) * k / 3.0;
        rep ? r->AddDouble(&m, f, v) : r->SetDouble(&m, f, v);
        break;
      }
      case gp::FieldDescriptor::CPPTYPE_FLOAT: {
        const float v = static_cast<float>(k) / 7.0f;
        rep ? r->AddFloat(&m, f, v) : r->SetFloat(&m, f, v);
        break;
      }
      case gp::FieldDescriptor::CPPTYPE_BOOL:
        rep ? r->AddBool(&m, f, k % 2 == 1) : r->SetBool(&m, f, true);  // false is the default
        break;
      case gp::FieldDescriptor::CPPTYPE_ENUM: {
        // Not the default (the first) value: the last one, or for a repeated field each in turn.
        const gp::EnumDescriptor* e = f->enum_type();
        const int index = rep ? k % e->value_count() : e->value_count() - 1;
        rep ? r->AddEnum(&m, f, e->value(index)) : r->SetEnum(&m, f, e->value(index));
        break;
      }
      case gp::FieldDescriptor::CPPTYPE_STRING: {
        std::string v = std::string(f->name()) + "-" + std::to_string(k) + "-\xc3\xa9\"\\";
        if (f->type() == gp::FieldDescriptor::TYPE_BYTES) v += std::string("\0\xff", 2);
        rep ? r->AddString(&m, f, v) : r->SetString(&m, f, v);
        break;
      }
      case gp::FieldDescriptor::CPPTYPE_MESSAGE:
        Fill(rep ? *r->AddMessage(&m, f) : *r->MutableMessage(&m, f));
        break;
    }
  }

  int variant_;
  int k_ = 0;
};

// The fill reached every field: singular ones are present (a proto3 scalar only when it is not
// its default), repeated ones have their three entries, messages are filled in turn.
void ExpectEveryFieldSet(const gp::Message& m, int variant, const std::string& path) {
  const gp::Descriptor* d = m.GetDescriptor();
  const gp::Reflection* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const gp::FieldDescriptor* f = d->field(i);
    const std::string at = path + "." + std::string(f->name());
    if (!Chosen(f, variant)) {
      EXPECT_FALSE(r->HasField(m, f)) << at << ": another member of its oneof is set";
      continue;
    }
    if (f->is_repeated()) {
      ASSERT_EQ(r->FieldSize(m, f), 3) << at;
      if (f->cpp_type() == gp::FieldDescriptor::CPPTYPE_MESSAGE)
        for (int n = 0; n < 3; ++n)
          ExpectEveryFieldSet(r->GetRepeatedMessage(m, f, n), variant, at + "[]");
    } else {
      ASSERT_TRUE(r->HasField(m, f)) << at;
      if (f->cpp_type() == gp::FieldDescriptor::CPPTYPE_MESSAGE)
        ExpectEveryFieldSet(r->GetMessage(m, f), variant, at);
    }
  }
}

int OneofVariants(const gp::Descriptor* d) {
  int n = 1;
  for (int i = 0; i < d->real_oneof_decl_count(); ++i)
    n = std::max(n, d->oneof_decl(i)->field_count());  // real oneofs come first
  return n;
}

class ProtoRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(ProtoRoundTrip, EveryFieldSurvivesBinaryJsonAndText) {
  const gp::Descriptor* d = gp::DescriptorPool::generated_pool()->FindMessageTypeByName(GetParam());
  ASSERT_NE(d, nullptr);
  const gp::Message* prototype = gp::MessageFactory::generated_factory()->GetPrototype(d);
  for (int variant = 0; variant < OneofVariants(d); ++variant) {
    SCOPED_TRACE("variant " + std::to_string(variant));
    std::unique_ptr<gp::Message> want(prototype->New());
    Filler(variant).Fill(*want);
    ExpectEveryFieldSet(*want, variant, d->name());

    std::string bytes;
    ASSERT_TRUE(want->SerializeToString(&bytes));
    std::unique_ptr<gp::Message> binary(prototype->New());
    ASSERT_TRUE(binary->ParseFromString(bytes));
    EXPECT_TRUE(gp::util::MessageDifferencer::Equals(*binary, *want))
        << "binary:\n"
        << binary->DebugString() << "want:\n"
        << want->DebugString();

    std::string json;
    ASSERT_TRUE(gp::util::MessageToJsonString(*want, &json).ok());
    std::unique_ptr<gp::Message> from_json(prototype->New());
    ASSERT_TRUE(gp::util::JsonStringToMessage(json, from_json.get()).ok()) << json;
    EXPECT_TRUE(gp::util::MessageDifferencer::Equals(*from_json, *want)) << json;

    std::string text;
    ASSERT_TRUE(gp::TextFormat::PrintToString(*want, &text));
    std::unique_ptr<gp::Message> from_text(prototype->New());
    ASSERT_TRUE(gp::TextFormat::ParseFromString(text, from_text.get())) << text;
    EXPECT_TRUE(gp::util::MessageDifferencer::Equals(*from_text, *want)) << text;
  }
}

std::string MessageName(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;  // saic.pb.PhaseRunState.Lane -> saic_pb_PhaseRunState_Lane
  std::replace(name.begin(), name.end(), '.', '_');
  return name;
}

INSTANTIATE_TEST_SUITE_P(Idl, ProtoRoundTrip, ::testing::ValuesIn(AllMessages()), MessageName);

TEST(ProtoFiles, EveryProtoFileInIdlIsLoaded) {
  std::vector<std::string> in_idl, loaded;
  for (const auto& entry : std::filesystem::directory_iterator(SAIC_IDL_DIR))
    if (entry.path().extension() == ".proto") in_idl.push_back(entry.path().filename().string());
  for (const gp::FileDescriptor* f : ProtoFiles())
    loaded.push_back(std::filesystem::path(std::string(f->name())).filename().string());
  std::sort(in_idl.begin(), in_idl.end());
  std::sort(loaded.begin(), loaded.end());
  EXPECT_EQ(loaded, in_idl) << "a .proto file in idl/ this test does not load";
}

}  // namespace

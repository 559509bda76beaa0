// Codebook, Q-table and result files: round trips, atomic writes, and a clear error for every
// kind of bad file (truncated, wrong type, wrong version, another grid, out-of-range codes).
#include "saic/files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "saic/check.h"

namespace saic {
namespace {

namespace fs = std::filesystem;

class Files : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("saic_files_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_F(Files, CodebookRoundTrip) {
  const Rendezvous env(EnvironmentParams{});
  Codebook cb{2, {}};
  for (int c = 0; c < env.num_cells(); ++c) cb.code.push_back(c % 4);
  WriteMessage(Path("cb"), CodebookToProto(cb, env, "saic", 1));
  pb::Codebook m;
  ReadMessage(Path("cb.pb"), &m);
  const Codebook back = CodebookFromProto(m, env, Path("cb.pb"));
  EXPECT_EQ(back.bits, 2);
  EXPECT_EQ(back.code, cb.code);
  EXPECT_TRUE(fs::exists(Path("cb.json")));
  const std::string json = ReadFile(Path("cb.json"));
  EXPECT_NE(json.find("\"scheme\": \"saic\""), std::string::npos) << json;
}

TEST_F(Files, BadCodebooksAreRefusedWithTheFileName) {
  const Rendezvous env(EnvironmentParams{});
  Codebook cb{1, std::vector<int>(static_cast<std::size_t>(env.num_cells()), 1)};
  const pb::Codebook good = CodebookToProto(cb, env, "saic", 1);
  {  // another grid
    EnvironmentParams four;
    four.grid = 4;
    four.goal = 6;
    const Rendezvous small(four);
    const std::string e = ErrorOf([&] { CodebookFromProto(good, small, "a.pb"); });
    EXPECT_NE(e.find("a.pb"), std::string::npos) << e;
    EXPECT_NE(e.find("8x8"), std::string::npos) << e;
  }
  {  // wrong version
    pb::Codebook m = good;
    m.set_format_version(9);
    EXPECT_NE(ErrorOf([&] { CodebookFromProto(m, env, "v.pb"); }).find("version"),
              std::string::npos);
  }
  {  // code out of range
    pb::Codebook m = good;
    m.set_code(5, 7);
    const std::string e = ErrorOf([&] { CodebookFromProto(m, env, "r.pb"); });
    EXPECT_NE(e.find("cell 6"), std::string::npos) << e;
  }
  {  // wrong size
    pb::Codebook m = good;
    m.mutable_code()->RemoveLast();
    EXPECT_NE(ErrorOf([&] { CodebookFromProto(m, env, "s.pb"); }).find("63 cells"),
              std::string::npos);
  }
}

TEST_F(Files, TruncatedOrForeignFilesAreRefused) {
  pb::Result r;
  r.set_format_version(1);
  r.set_scheme("saic");
  r.set_objective(6.1);
  WriteMessage(Path("result"), r);
  std::string bytes = ReadFile(Path("result.pb"));
  {
    std::ofstream(Path("truncated.pb"), std::ios::binary) << bytes.substr(0, bytes.size() - 3);
    pb::Result back;
    const std::string e = ErrorOf([&] { ReadMessage(Path("truncated.pb"), &back); });
    EXPECT_NE(e.find("truncated.pb"), std::string::npos) << e;
  }
  {
    std::ofstream(Path("text.pb"), std::ios::binary) << "this is not a protobuf \xff\xff\xff";
    pb::Codebook back;
    EXPECT_FALSE(ErrorOf([&] { ReadMessage(Path("text.pb"), &back); }).empty());
  }
  EXPECT_FALSE(ErrorOf([&] {
                 pb::Result x;
                 ReadMessage(Path("missing.pb"), &x);
               }).empty());
}

TEST_F(Files, AtomicWriteLeavesNoTemporaryAndReplacesWhole) {
  WriteFileAtomically(Path("a.txt"), "first");
  WriteFileAtomically(Path("a.txt"), "second");
  EXPECT_EQ(ReadFile(Path("a.txt")), "second");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  // A folder that does not exist: an error, and nothing is created.
  EXPECT_THROW(WriteFileAtomically(Path("no/such/dir/b.txt"), "x"), InputError);
  EXPECT_FALSE(fs::exists(Path("no")));
}

}  // namespace
}  // namespace saic

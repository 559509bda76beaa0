// The bad-file sweep: for every kind of file a run reads (config text,
// codebook, Q-table, result, checkpoint, run state) many damaged variants (truncated at
// several lengths, another message's bytes, another format version, another grid or lane
// count, values out of range) go to the real readers: saic-lab train and evaluate as
// processes, CheckpointStore::Resume / ReadRun with the objects' Restore in-process. Each must
// give one InputError line that names the file (exit status 2 for saic-lab, no signal), and
// leave every file already written byte for byte as it was. A truncation that leaves a
// complete message (protobuf has no end marker) may be accepted only if it evaluates to
// the same result. The counts are printed at the end.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include "saic/check.h"
#include "saic/checkpoint.h"
#include "saic/files.h"

extern char** environ;

namespace saic {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::map<std::string, int>& Tried() {
  static std::map<std::string, int> tried;
  return tried;
}
std::map<std::string, int>& AcceptedPrefixes() {
  static std::map<std::string, int> accepted;
  return accepted;
}

// Prints the counts when the tests end.
class Counts : public ::testing::Environment {
 public:
  void TearDown() override {
    std::printf("bad-file sweep, inputs tried per kind:");
    for (const auto& [kind, n] : Tried()) {
      std::printf(" %s %d", kind.c_str(), n);
      if (AcceptedPrefixes().count(kind))
        std::printf(" (%d truncations left a complete message: accepted, same result)",
                    AcceptedPrefixes()[kind]);
    }
    std::printf("\n");
  }
};
[[maybe_unused]] ::testing::Environment* const kCounts =
    ::testing::AddGlobalTestEnvironment(new Counts);

struct Outcome {
  bool exited = false;
  int code = -1;
  int signal = 0;
  std::string out, err;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Spit(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// Runs a program with stdout and stderr to files; waits for it.
Outcome Spawn(const std::vector<std::string>& args, const fs::path& scratch) {
  const std::string out = (scratch / "stdout").string(), err = (scratch / "stderr").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  Outcome o;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return o;
  int status = 0;
  waitpid(pid, &status, 0);
  o.exited = WIFEXITED(status);
  o.code = o.exited ? WEXITSTATUS(status) : -1;
  o.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  o.out = Slurp(out);
  o.err = Slurp(err);
  return o;
}

// Every file under dir, by relative path, with its bytes.
std::map<std::string, std::string> Contents(const fs::path& dir) {
  std::map<std::string, std::string> m;
  if (!fs::exists(dir)) return m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = Slurp(e.path());
  return m;
}

template <class M>
std::string Bytes(const M& m) {
  std::string s;
  EXPECT_TRUE(m.SerializeToString(&s));
  return s;
}

template <class M>
M Parse(const std::string& bytes) {
  M m;
  EXPECT_TRUE(m.ParseFromString(bytes));
  return m;
}

// The message of a refusal: one line, naming `file` first, containing `want`.
void ExpectNamed(const std::string& what, const std::string& file, const std::string& want,
                 const std::string& context) {
  EXPECT_EQ(what.find('\n'), std::string::npos) << context << ": " << what;
  EXPECT_EQ(what.rfind(file + ":", 0), 0u) << context << ": does not name " << file << ": " << what;
  EXPECT_NE(what.find(want), std::string::npos) << context << ": no '" << want << "' in: " << what;
}

// Lengths to truncate a file of `size` bytes at: all of them for small files, else a spread.
std::vector<std::size_t> Cuts(std::size_t size) {
  std::vector<std::size_t> cuts;
  const std::size_t step = size <= 256 ? 1 : size / 97 + 1;
  for (std::size_t k = 0; k < size; k += step) cuts.push_back(k);
  for (std::size_t k = 1; k <= 3 && k <= size; ++k) cuts.push_back(size - k);
  return cuts;
}

std::string Garbage(std::size_t n, unsigned seed) {
  std::mt19937 g(seed);
  std::string s(n, '\0');
  for (auto& c : s) c = static_cast<char>(g() & 0xff);
  return s;
}

// ---------------------------------------------------------------------------------------------
// saic-lab over a run's files.

class LabFiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("saic_bad_files_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "configs");
    std::string cfg = Slurp(fs::path(SAIC_CONFIG_DIR) / "best.pbtxt");
    auto sub = [&](const std::string& a, const std::string& b) {
      const auto at = cfg.find(a);
      ASSERT_NE(at, std::string::npos) << a;
      cfg.replace(at, a.size(), b);
    };
    sub("grid: 8 goal: 22", "grid: 4 goal: 6");
    sub("episodes: 200000", "episodes: 3000 lanes: 2");
    config_text_ = cfg;
    config_ = (root_ / "configs" / "good.pbtxt").string();
    Spit(config_, cfg);
    for (const char* scheme : {"pac", "centralized"}) {
      const fs::path out = root_ / (std::string("good_") + scheme);
      const Outcome o = Spawn({SAIC_LAB, "train", "--config", config_, "--scheme", scheme, "--bits",
                               "1", "--seed", "3", "--out", out.string()},
                              root_);
      ASSERT_EQ(o.code, 0) << o.err;
      const Outcome e =
          Spawn({SAIC_LAB, "evaluate", "--config", config_, "--codebooks", out.string()}, root_);
      ASSERT_EQ(e.code, 0) << e.err;
      ASSERT_NE(e.out.find("the same"), std::string::npos) << e.out;
      good_out_[scheme] = e.out;
    }
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  // A copy of a good run's folder with `file` replaced by `bytes` (or removed).
  static fs::path Work(const std::string& run, const std::string& file,
                       const std::optional<std::string>& bytes) {
    const fs::path w = root_ / "work";
    fs::remove_all(w);
    fs::copy(root_ / ("good_" + run), w, fs::copy_options::recursive);
    if (bytes)
      Spit(w / file, *bytes);
    else
      fs::remove(w / file);
    return w;
  }

  // saic-lab evaluate over the run with one file damaged: refused (exit 2, one line naming
  // the file), or for a truncation a complete message giving the same result; nothing changed.
  static void Evaluate(const std::string& kind, const std::string& run, const std::string& file,
                       const std::optional<std::string>& bytes, const std::string& want,
                       bool truncation = false) {
    const fs::path w = Work(run, file, bytes);
    const auto before = Contents(w);
    const Outcome o =
        Spawn({SAIC_LAB, "evaluate", "--config", config_, "--codebooks", w.string()}, root_);
    ++Tried()[kind];
    const std::string ctx = kind + " " + file + " (" + want + ")";
    ASSERT_TRUE(o.exited) << ctx << ": killed by signal " << o.signal;
    EXPECT_EQ(Contents(w), before) << ctx << ": a file changed";
    if (truncation && o.code == 0) {  // the same J, equal to the result's
      EXPECT_EQ(o.out.substr(0, o.out.find('\n')),
                good_out_[run].substr(0, good_out_[run].find('\n')))
          << ctx;
      EXPECT_NE(o.out.find("the same"), std::string::npos) << ctx << ": " << o.out;
      ++AcceptedPrefixes()[kind];
      return;
    }
    EXPECT_EQ(o.code, 2) << ctx << ": " << o.err;
    const auto tag = o.err.find("[error] ");
    ASSERT_NE(tag, std::string::npos) << ctx << ": " << o.err;
    EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << ctx << ": more than one line: " << o.err;
    std::string msg = o.err.substr(tag + 8);
    if (!msg.empty() && msg.back() == '\n') msg.pop_back();
    ExpectNamed(msg, (w / file).string(), want, ctx);
  }

  static std::string Good(const std::string& run, const std::string& file) {
    return Slurp(root_ / ("good_" + run) / file);
  }

  static fs::path root_;
  static std::string config_, config_text_;
  static std::map<std::string, std::string> good_out_;
};
fs::path LabFiles::root_;
std::string LabFiles::config_, LabFiles::config_text_;
std::map<std::string, std::string> LabFiles::good_out_;

Rendezvous Grid(int n, int goal) {
  EnvironmentParams e;
  e.grid = n;
  e.goal = goal;
  return Rendezvous(e);
}

TEST_F(LabFiles, Codebooks) {
  const std::string f = "codebook_agent1.pb", good = Good("pac", f);
  for (std::size_t n : Cuts(good.size()))
    Evaluate("codebook", "pac", f, good.substr(0, n), "", true);
  Evaluate("codebook", "pac", f, std::nullopt, "cannot open");
  for (const std::string& other : {Good("pac", "result.pb"), Good("pac", "qtable_agent1.pb"),
                                   config_text_, Garbage(300, 1), Garbage(7, 2)})
    Evaluate("codebook", "pac", f, other, "");
  const auto m = Parse<pb::Codebook>(good);
  auto with = [&](const std::function<void(pb::Codebook&)>& change, const std::string& want) {
    pb::Codebook c = m;
    change(c);
    Evaluate("codebook", "pac", f, Bytes(c), want);
  };
  for (unsigned v : {0u, 2u, 99u})
    with([&](pb::Codebook& c) { c.set_format_version(v); }, "format version");
  Codebook wide{1, std::vector<int>(64, 1)};
  Evaluate("codebook", "pac", f, Bytes(CodebookToProto(wide, Grid(8, 22), "pac", 1)), "8x8 grid");
  Codebook five{1, std::vector<int>(25, 0)};
  Evaluate("codebook", "pac", f, Bytes(CodebookToProto(five, Grid(5, 13), "pac", 1)), "5x5 grid");
  with([](pb::Codebook& c) { c.set_goal(7); }, "goal 7");
  with([](pb::Codebook& c) { c.mutable_code()->RemoveLast(); }, "15 cells");
  with([](pb::Codebook& c) { c.add_code(0); }, "17 cells");
  with([](pb::Codebook& c) { c.set_code(3, 2); }, "code 2, outside 0..1");
  with([](pb::Codebook& c) { c.set_code(0, 0x80000000u); }, "outside 0..1");
  with([](pb::Codebook& c) { c.set_bits(17); }, "bits 17");
  with([](pb::Codebook& c) { c.set_bits(2); }, "B = 2");
  with([](pb::Codebook& c) { c.set_agent(2); }, "agent 2");
  with([](pb::Codebook& c) { c.set_scheme("saic"); }, "scheme 'saic'");
}

TEST_F(LabFiles, QTables) {
  const std::string f = "qtable_agent1.pb", good = Good("pac", f);
  for (std::size_t n : Cuts(good.size())) Evaluate("qtable", "pac", f, good.substr(0, n), "", true);
  Evaluate("qtable", "pac", f, std::nullopt, "cannot open");
  for (const std::string& other : {Good("pac", "result.pb"), Good("pac", "codebook_agent1.pb"),
                                   config_text_, Garbage(3000, 3), Garbage(5, 4)})
    Evaluate("qtable", "pac", f, other, "");
  const auto m = Parse<pb::QTable>(good);
  auto with = [&](const std::function<void(pb::QTable&)>& change, const std::string& want) {
    pb::QTable t = m;
    change(t);
    Evaluate("qtable", "pac", f, Bytes(t), want);
  };
  for (unsigned v : {0u, 2u})
    with([&](pb::QTable& t) { t.set_format_version(v); }, "format version");
  with([](pb::QTable& t) { t.set_state_layout("joint"); }, "a joint table");
  with([](pb::QTable& t) { t.set_state_layout("cells"); }, "neither joint nor own_code");
  with([](pb::QTable& t) { t.set_grid(8); }, "8x8 grid");
  with([](pb::QTable& t) { t.set_goal(22); }, "goal 22");
  with([](pb::QTable& t) { t.set_received_codes(4); }, "received_codes 4");
  with([](pb::QTable& t) { t.set_num_states(t.num_states() + 1); }, "33 states");
  with([](pb::QTable& t) { t.set_num_actions(25); }, "x 25 actions");
  with([](pb::QTable& t) { t.mutable_q()->RemoveLast(); }, "159 q values");
  with([](pb::QTable& t) { t.add_visits(1); }, "161 visit counts");
  with([](pb::QTable& t) { t.clear_q(); }, "0 q values");
  for (double v : {kNaN, kInf, -kInf}) with([&](pb::QTable& t) { t.set_q(17, v); }, "q[17]");
  for (double v : {-1.0, kNaN, kInf})
    with([&](pb::QTable& t) { t.set_visits(5, v); }, "visit count 5");
  with([](pb::QTable& t) { t.set_scheme("saic"); }, "scheme 'saic'");
  with([](pb::QTable& t) { t.set_agents(0, 2); }, "agent(s) 2");
  with([](pb::QTable& t) { t.add_agents(2); }, "2 agent(s)");
  // A centralized run's table.
  const std::string c = "qtable_centralized.pb", cgood = Good("centralized", c);
  for (std::size_t n : Cuts(cgood.size()))
    Evaluate("qtable", "centralized", c, cgood.substr(0, n), "", true);
  const auto cm = Parse<pb::QTable>(cgood);
  auto cwith = [&](const std::function<void(pb::QTable&)>& change, const std::string& want) {
    pb::QTable t = cm;
    change(t);
    Evaluate("qtable", "centralized", c, Bytes(t), want);
  };
  cwith([](pb::QTable& t) { t.set_state_layout("own_code"); }, "a own_code table");
  cwith([](pb::QTable& t) { t.set_q(100, kNaN); }, "q[100]");
  cwith([](pb::QTable& t) { t.set_num_actions(5); }, "x 5 actions");
  cwith([](pb::QTable& t) { t.mutable_visits()->RemoveLast(); }, "visit counts");
  Evaluate("qtable", "centralized", c, Good("pac", "qtable_agent1.pb"), "own_code");
}

TEST_F(LabFiles, Results) {
  const std::string f = "result.pb", good = Good("pac", f);
  for (std::size_t n : Cuts(good.size())) Evaluate("result", "pac", f, good.substr(0, n), "", true);
  for (const std::string& other :
       {Good("pac", "qtable_agent1.pb"), Good("pac", "codebook_agent1.pb"), config_text_,
        Garbage(200, 5)})
    Evaluate("result", "pac", f, other, "");
  const auto m = Parse<pb::Result>(good);
  auto with = [&](const std::function<void(pb::Result&)>& change, const std::string& want) {
    pb::Result r = m;
    change(r);
    Evaluate("result", "pac", f, Bytes(r), want);
  };
  for (unsigned v : {0u, 1u, 3u})  // 1: the version before lane_steps
    with([&](pb::Result& r) { r.set_format_version(v); }, "format version");
  with([](pb::Result& r) { r.set_scheme("pca"); }, "unknown scheme 'pca'");
  with([](pb::Result& r) { r.set_bits(0); }, "bits 0");
  with([](pb::Result& r) { r.set_bits(17); }, "bits 17");
  with([](pb::Result& r) { r.set_scheme("centralized"); }, "bits 1 for scheme centralized");
  with([](pb::Result& r) { r.set_episodes(0); }, "episodes 0");
  with([](pb::Result& r) { r.set_lanes(0); }, "lanes 0");
  with([](pb::Result& r) { r.set_lanes(5000); }, "lanes 5000");
  for (double v : {0.0, -1.0, kNaN, kInf})
    with([&](pb::Result& r) { r.set_optimum(v); }, "optimum");
  for (double v : {kNaN, kInf, -kInf})
    with([&](pb::Result& r) { r.set_objective(v); }, "objective");
  with(
      [](pb::Result& r) {
        r.set_objective(r.optimum() * 1.01);
        r.set_normalized(1.01);
      },
      "exceeds the optimum");
  with([](pb::Result& r) { r.set_normalized(r.normalized() + 0.01); },
       "is not objective / optimum");
  with(
      [](pb::Result& r) {  // consistent in itself, but the J* of another task
        r.set_optimum(r.optimum() * 2);
        r.set_normalized(r.objective() / r.optimum());
      },
      "the config's task has J*");
  with([](pb::Result& r) { r.set_training_return(kNaN); }, "training return");
  with([](pb::Result& r) { r.set_lane_steps(-1); }, "lane_steps -1");
  with([](pb::Result& r) { r.set_seconds(-1); }, "seconds -1");
  with([](pb::Result& r) { r.set_closed_form_optimum(kInf); }, "closed_form_optimum");
}

TEST_F(LabFiles, ConfigsRefusedBeforeAnythingIsWritten) {
  std::vector<std::pair<std::string, std::string>> variants;  // text, expected
  auto sub = [&](const std::string& a, const std::string& b, const std::string& want) {
    std::string t = config_text_;
    const auto at = t.find(a);
    ASSERT_NE(at, std::string::npos) << a;
    t.replace(at, a.size(), b);
    variants.emplace_back(t, want);
  };
  sub("format_version: 1", "format_version: 2", "format_version: version 2 is not supported");
  sub("goal: 6", "goal: 99", "environment.goal: 99 is outside the 4x4 grid");
  sub("grid: 4", "grid: 1", "environment.grid: 1 is outside 2..64");
  sub("grid: 4 goal: 6", "grid: 4 goal: 6 gamma: 1.0", "environment.gamma: 1 is outside [0,1)");
  sub("grid: 4 goal: 6", "grid: 4 goal: 6 start_weights: [1, 2]", "environment.start_weights");
  sub("grid: 4 goal: 6", "grid: 4 goal: 6 colour: 3", "colour");
  sub("episodes: 3000", "episodes: 0", "training.episodes: K = 0 must be >= 1");
  sub("lanes: 2", "lanes: 0", "training.lanes: 0 is outside 1..4096");
  sub("alpha: 1.0", "alpha: 2.0", "centralized.alpha: 2 is outside (0,1]");
  sub("alpha: 1.0", "alpha: \"one\"", "Expected double");
  sub("exploration: UCB", "exploration: SOFTMAX", "SOFTMAX");
  sub("ucb_c: 12.5", "ucb_c: -1", "centralized.ucb_c: -1 must be >= 0");
  sub("epsilon_end: 0.01", "epsilon_end: nan", "epsilon_end: nan is outside [0,1]");
  sub("hysteretic_beta: 0.005", "hysteretic_beta: 1.5", "hysteretic_beta: 1.5 is outside [0,1]");
  sub("bits: 2 budget: 2", "bits: 0 budget: 2", "communication.bits: B = 0 must be >= 1");
  sub("bits: 2 budget: 2", "bits: 3 budget: 2", "exceeds the channel budget C = 2");
  sub("bits: 2 budget: 2", "bits: 2 budget: 31", "C = 31 must be <= 30");
  sub("q_source: LEARNED", "q_source: 7", "q_source");
  // Truncated inside a block: an unclosed message.
  for (std::size_t at = config_text_.find('{'); at != std::string::npos;
       at = config_text_.find('{', at + 1))
    for (std::size_t extra : {1, 6}) variants.emplace_back(config_text_.substr(0, at + extra), "");
  variants.emplace_back(Good("pac", "codebook_agent1.pb"), "");
  variants.emplace_back(Good("pac", "result.json"), "");
  variants.emplace_back(Garbage(100, 6), "");
  const fs::path w = root_ / "existing";
  fs::remove_all(w);
  fs::copy(root_ / "good_pac", w, fs::copy_options::recursive);
  int k = 0;
  for (const auto& [text, want] : variants) {
    const std::string path =
        (root_ / "configs" / ("bad" + std::to_string(k++) + ".pbtxt")).string();
    Spit(path, text);
    for (const std::string cmd : {"train", "evaluate"}) {
      const auto before = Contents(w);
      std::vector<std::string> args{SAIC_LAB, cmd, "--config", path};
      if (cmd == "train")
        args.insert(args.end(), {"--scheme", "pac", "--bits", "1", "--out", w.string()});
      else
        args.insert(args.end(), {"--codebooks", w.string()});
      const Outcome o = Spawn(args, root_);
      ++Tried()["config"];
      const std::string ctx = cmd + " with config " + std::to_string(k - 1) + " (" + want + ")";
      ASSERT_TRUE(o.exited) << ctx << ": signal " << o.signal;
      EXPECT_EQ(o.code, 2) << ctx << ": " << o.err;
      EXPECT_EQ(Contents(w), before) << ctx << ": the run's files changed";
      const auto tag = o.err.find("[error] ");
      ASSERT_NE(tag, std::string::npos) << ctx << ": " << o.err;
      EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << ctx << ": " << o.err;
      std::string msg = o.err.substr(tag + 8);
      if (!msg.empty() && msg.back() == '\n') msg.pop_back();
      ExpectNamed(msg, path, want, ctx);
    }
  }
}

// evaluate rebuilds the trainer's greedy policies exactly, for every scheme.
TEST_F(LabFiles, EvaluateReproducesTheTrainersObjective) {
  for (const char* scheme : {"saic", "cic", "nocomm", "full_information"}) {
    const fs::path out = root_ / (std::string("every_") + scheme);
    const Outcome t = Spawn({SAIC_LAB, "train", "--config", config_, "--scheme", scheme, "--bits",
                             "2", "--seed", "5", "--out", out.string()},
                            root_);
    ASSERT_EQ(t.code, 0) << t.err;
    const Outcome e =
        Spawn({SAIC_LAB, "evaluate", "--config", config_, "--codebooks", out.string()}, root_);
    EXPECT_EQ(e.code, 0) << scheme << ": " << e.out << e.err;
    EXPECT_NE(e.out.find("the same"), std::string::npos) << scheme << ": " << e.out;
  }
  // With explicit files, and with another seed: then not compared with the result.
  const fs::path g = root_ / "good_pac";
  const Outcome e = Spawn({SAIC_LAB,       "evaluate",
                           "--config",     config_,
                           "--scheme",     "pac",
                           "--bits",       "1",
                           "--seed",       "3",
                           "--codebook-1", (g / "codebook_agent1.pb").string(),
                           "--codebook-2", (g / "codebook_agent2.pb").string(),
                           "--qtable-1",   (g / "qtable_agent1.pb").string(),
                           "--qtable-2",   (g / "qtable_agent2.pb").string(),
                           "--result",     (g / "result.pb").string()},
                          root_);
  EXPECT_EQ(e.code, 0) << e.err;
  EXPECT_EQ(e.out, good_out_["pac"]);
  const Outcome other = Spawn(
      {SAIC_LAB, "evaluate", "--config", config_, "--codebooks", g.string(), "--seed", "4"}, root_);
  EXPECT_EQ(other.code, 0) << other.err;
  EXPECT_NE(other.out.find("not compared"), std::string::npos) << other.out;
}

// ---------------------------------------------------------------------------------------------
// Checkpoints and run states, through CheckpointStore::Resume / ReadRun and the objects'
// Restore, as the processes call them.

class CheckpointFiles : public ::testing::Test {
 protected:
  static constexpr int kLanes = 3;
  static constexpr std::uint64_t kPurpose = 77, kTick = 40;

  CheckpointFiles() : env_(Env()) {
    lp_.gamma = env_.gamma();
    lp_.update = UpdateRule::kLenient;  // temperatures or lenient counts, and UCB's 1/sqrt(N)
  }
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("saic_bad_ckpt_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static Rendezvous Env() {
    EnvironmentParams e;
    e.grid = 4;
    e.goal = 6;
    e.step_cap = 10;
    return Rendezvous(e);
  }
  PhaseOptions Opt(int lanes) const {
    PhaseOptions o;
    o.episodes = 60;
    o.lanes = lanes;
    o.seed = 9;
    o.purpose = kPurpose;
    return o;
  }
  std::array<Codebook, kNumAgents> Codes() const {
    std::array<Codebook, kNumAgents> c;
    for (auto& cb : c) {
      cb.bits = 1;
      for (int x = 0; x < env_.num_cells(); ++x) cb.code.push_back(x % 2);
    }
    return c;
  }

  // The checkpoints of a phase of `lanes` lanes at kTick: environment, agent1, channel,
  // coordinator (a centralized phase), as the processes write them.
  std::map<std::string, pb::Checkpoint> Take(int lanes) const {
    std::map<std::string, pb::Checkpoint> out;
    const PhaseOptions opt = Opt(lanes);
    DecentralizedTeam team(env_, Codes(), lp_, opt, {.budget = 1, .erasure = 0.1});
    PhaseRun run(env_, team, opt);
    for (std::uint64_t t = 0; t < kTick; ++t) EXPECT_TRUE(run.Step());
    auto base = [&] {
      pb::Checkpoint c;
      c.set_purpose(kPurpose);
      c.set_tick(kTick);
      c.set_lanes(lanes);
      c.set_episodes(opt.episodes);
      return c;
    };
    ToProto(run.snapshot(), (out["environment"] = base()).mutable_environment());
    ToProto(team.agent(0).snapshot(), (out["agent1"] = base()).mutable_team());
    ToProto(team.lane_channel().snapshot(), (out["channel"] = base()).mutable_channel());
    LearnerParams ucb;
    ucb.gamma = env_.gamma();
    CentralizedTeam central(env_, ucb, opt);
    PhaseRun crun(env_, central, opt);
    for (std::uint64_t t = 0; t < kTick; ++t) EXPECT_TRUE(crun.Step());
    ToProto(central.snapshot(), (out["coordinator"] = base()).mutable_team());
    return out;
  }

  // Resumes process `who` of a kLanes phase from its store, restoring into fresh objects.
  void Resume(const std::string& who) const {
    const CheckpointStore store(dir_.string(), who);
    const PhaseOptions opt = Opt(kLanes);
    DecentralizedTeam team(env_, Codes(), lp_, opt, {.budget = 1, .erasure = 0.1});
    PhaseRun run(env_, team, opt);
    LearnerParams ucb;
    ucb.gamma = env_.gamma();
    CentralizedTeam central(env_, ucb, opt);
    store.Resume(run_, kPurpose, kTick, kLanes, opt.episodes, [&](const pb::Checkpoint& c) {
      if (who == "environment") {
        if (!c.has_environment()) throw InputError("not an environment checkpoint");
        run.Restore(FromProto(c.environment()));
      } else if (who == "channel") {
        if (!c.has_channel()) throw InputError("not a channel checkpoint");
        team.lane_channel().Restore(FromProto(c.channel()));
      } else {
        if (!c.has_team()) throw InputError("not a learner checkpoint");
        if (who == "agent1")
          team.agent(0).Restore(FromProto(c.team()));
        else
          central.Restore(FromProto(c.team()));
      }
    });
  }

  // Writes every good checkpoint and run state, then `bytes` over `who`'s checkpoint: refused
  // with one line naming the file; every file as it was.
  void Expect(const std::string& who, const std::string& bytes, const std::string& want) {
    fs::remove_all(dir_);
    for (const auto& [name, c] : good_) {
      CheckpointStore store(dir_.string(), name);
      store.Write(run_, c);
      store.WriteRun(run_, pb::RunState());
    }
    const CheckpointStore store(dir_.string(), who);
    const std::string path = store.PathOf(kPurpose, kTick);
    Spit(path, bytes);
    const auto before = Contents(dir_);
    ++Tried()["checkpoint"];
    std::string what = "accepted";
    try {
      Resume(who);
    } catch (const InputError& e) {
      what = e.what();
    }
    ExpectNamed(what, path, want, who + " (" + want + ")");
    EXPECT_EQ(Contents(dir_), before) << who << ": a file changed";
  }
  // The same for a field-level change of `who`'s good checkpoint.
  void Change(const std::string& who, const std::function<void(pb::Checkpoint&)>& change,
              const std::string& want) {
    pb::Checkpoint c = good_.at(who);
    c.set_format_version(kCheckpointFormat);
    c.set_process(who);
    c.set_run_id(run_.run_id);
    c.set_seed(run_.seed);
    c.set_config(run_.config);
    change(c);
    Expect(who, Bytes(c), want);
  }

  // An agent's greedy-execution checkpoint.
  static pb::Checkpoint good_checkpoint() {
    pb::Checkpoint c;
    c.set_purpose(kPurpose);
    c.set_tick(kTick);
    c.set_lanes(kLanes);
    c.set_episodes(60);
    c.set_greedy_execution_budget(1);
    return c;
  }

  Rendezvous env_;
  LearnerParams lp_;
  fs::path dir_;
  RunIdentity run_{11, 9, "small"};
  std::map<std::string, pb::Checkpoint> good_;
};

TEST_F(CheckpointFiles, GoodOnesResume) {
  good_ = Take(kLanes);
  for (const auto& [who, c] : good_) {
    CheckpointStore store(dir_.string(), who);
    store.Write(run_, c);
    EXPECT_NO_THROW(Resume(who)) << who;
  }
}

TEST_F(CheckpointFiles, BadOnesAreRefusedNamingTheFile) {
  good_ = Take(kLanes);
  const auto four = Take(4);
  for (const auto& [who, c] : good_) {
    pb::Checkpoint full = c;
    full.set_format_version(kCheckpointFormat);
    full.set_process(who);
    full.set_run_id(run_.run_id);
    full.set_seed(run_.seed);
    full.set_config(run_.config);
    const std::string bytes = Bytes(full);
    for (std::size_t n : Cuts(bytes.size())) Expect(who, bytes.substr(0, n), "");
    pb::RunState rs;
    rs.set_process(who);
    Expect(who, Bytes(rs), "");
    pb::Result r;
    r.set_scheme("pac");
    r.set_objective(3.0);
    Expect(who, Bytes(r), "");
    Expect(who, Garbage(500, 7), "");
    Change(
        who, [](pb::Checkpoint& k) { k.set_format_version(1); }, "format version 1");
    Change(
        who, [](pb::Checkpoint& k) { k.set_run_id(12); }, "of run 12");
    Change(
        who, [](pb::Checkpoint& k) { k.set_process("agent2"); }, "written by 'agent2'");
    Change(
        who, [](pb::Checkpoint& k) { k.set_tick(kTick + 1); }, "not what its name says");
    Change(
        who, [](pb::Checkpoint& k) { k.set_episodes(61); }, "61 episodes");
    const pb::Checkpoint& other = four.at(who);  // the same process in a 4-lane phase
    auto hold_four = [&](pb::Checkpoint& k) {
      if (other.has_environment()) *k.mutable_environment() = other.environment();
      if (other.has_team()) *k.mutable_team() = other.team();
      if (other.has_channel()) *k.mutable_channel() = other.channel();
    };
    Change(
        who, [&](pb::Checkpoint& k) { k.set_lanes(4), hold_four(k); }, "a checkpoint of 4 lanes");
    Change(who, hold_four,
           who == "channel" ? "8 streams, the phase has 6" : "4 lanes, the phase has 3");
    Change(
        who, [](pb::Checkpoint& k) { k.set_greedy_execution_budget(3); }, "not a");
  }
  // Values out of range, kind by kind.
  auto team = [&](const std::string& who, const std::function<void(pb::TeamState&)>& f,
                  const std::string& want) {
    Change(
        who, [&](pb::Checkpoint& k) { f(*k.mutable_team()); }, want);
  };
  for (const std::string who : {"agent1", "coordinator"}) {
    SCOPED_TRACE(who);
    for (double v : {kNaN, kInf, -kInf})
      team(
          who, [&](pb::TeamState& t) { t.mutable_learner()->set_q(3, v); }, "q[3]");
    team(
        who, [](pb::TeamState& t) { t.mutable_learner()->set_n(2, -1); }, "visit count[2]");
    team(
        who, [](pb::TeamState& t) { t.mutable_learner()->set_n(2, kNaN); }, "visit count[2]");
    team(
        who, [](pb::TeamState& t) { t.mutable_learner()->set_t(-5); }, "step count -5");
    team(
        who, [](pb::TeamState& t) { t.mutable_learner()->mutable_q()->RemoveLast(); }, "q has");
    team(
        who, [](pb::TeamState& t) { t.mutable_learner()->add_n(1); }, "visit counts has");
    team(
        who, [](pb::TeamState& t) { t.set_x(1, 100000); }, "lane 1's state 100000");
    team(
        who, [](pb::TeamState& t) { t.set_x(0, -1); }, "lane 0's state -1");
    team(
        who, [](pb::TeamState& t) { t.set_a(2, 25); }, "lane 2's action 25");
    team(
        who, [](pb::TeamState& t) { t.set_x_next(0, 100000); }, "next state");
    team(
        who, [](pb::TeamState& t) { t.set_x_final(1, -3); }, "final state");
    team(
        who, [](pb::TeamState& t) { t.mutable_rng(0)->clear_s(); }, "0 words");
    team(
        who,
        [](pb::TeamState& t) {
          for (int k = 0; k < 4; ++k) t.mutable_rng(1)->set_s(k, 0);
        },
        "all zero");
    team(
        who, [](pb::TeamState& t) { t.mutable_rng()->RemoveLast(); }, "2 lanes");
  }
  team(
      "coordinator",
      [](pb::TeamState& t) {  // a count below count_init
        t.mutable_learner()->set_n(4, -1.0);
      },
      "visit count[4]");
  team(
      "agent1",
      [](pb::TeamState& t) {
        auto* l = t.mutable_learner();
        if (l->temperature_size() > 0)
          l->set_temperature(0, 2.0);
        else
          l->set_lenient_updates(0, 1u << 30);
      },
      "lenient");
  auto phase = [&](const std::function<void(pb::PhaseRunState&)>& f, const std::string& want) {
    Change(
        "environment", [&](pb::Checkpoint& k) { f(*k.mutable_environment()); }, want);
  };
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(0)->set_episode(1000); },
        "lane 0: episode 1000");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(1)->set_episode(-2); }, "lane 1: episode -2");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(1)->set_episode(s.lanes(0).episode()); },
        "two lanes in one episode");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(2)->set_cell(1, 16); }, "cell 16");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(2)->set_cell(0, -1); }, "cell -1");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(0)->set_actions(0, 5); }, "action 5");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(0)->add_actions(1); }, "3 actions");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(0)->set_step(-1); }, "step -1");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(0)->set_step(11); }, "step 11");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(0)->set_still(-1); }, "still count -1");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(1)->set_ret(kNaN); },
        "return, reward or discount");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(1)->set_discount(2.0); },
        "return, reward or discount");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(1)->set_reward(kInf); },
        "return, reward or discount");
  phase([](pb::PhaseRunState& s) { s.mutable_lanes(2)->clear_rng(); }, "0 words");
  phase([](pb::PhaseRunState& s) { s.set_active(s.active() - 1); }, "busy lanes");
  phase([](pb::PhaseRunState& s) { s.set_finished(s.finished() + 1); }, "busy lanes");
  phase([](pb::PhaseRunState& s) { s.set_started(61); }, "counters out of range");
  phase([](pb::PhaseRunState& s) { s.set_finished(-1); }, "counters out of range");
  phase([](pb::PhaseRunState& s) { s.set_tick(-1); }, "counters out of range");
  phase([](pb::PhaseRunState& s) { s.set_lane_steps(-1); }, "counters out of range");
  phase([](pb::PhaseRunState& s) { s.set_lane_steps(kLanes * kTick + 1); },
        "lane-steps in 40 ticks");
  phase([](pb::PhaseRunState& s) { s.set_stuck_episodes(s.finished() + 1); }, "stuck");
  phase([](pb::PhaseRunState& s) { s.set_truncated_episodes(-1); }, "truncated");
  phase([](pb::PhaseRunState& s) { s.set_return_sum(kNaN); }, "sum of the returns");
  phase([](pb::PhaseRunState& s) { s.set_return_sum(-kInf); }, "sum of the returns");
  phase([](pb::PhaseRunState& s) { s.set_visits(3, -1); }, "visit count");
  phase([](pb::PhaseRunState& s) { s.set_visits(3, kNaN); }, "visit count");
  phase([](pb::PhaseRunState& s) { s.add_visits(1); }, "visit counts");
  phase([](pb::PhaseRunState& s) { s.add_visits(1), s.add_visits(1); }, "visits of 17 cells");
  auto channel = [&](const std::function<void(pb::ChannelState&)>& f, const std::string& want) {
    Change(
        "channel", [&](pb::Checkpoint& k) { f(*k.mutable_channel()); }, want);
  };
  channel([](pb::ChannelState& c) { c.set_erased(c.messages() + 1); }, "inconsistent counters");
  channel([](pb::ChannelState& c) { c.set_truncated(c.messages() + 1); }, "inconsistent counters");
  channel([](pb::ChannelState& c) { c.set_flipped_bits(c.bits() + 1); }, "inconsistent counters");
  channel([](pb::ChannelState& c) { c.set_bits(31 * c.messages()); }, "inconsistent counters");
  channel([](pb::ChannelState& c) { c.add_rng()->CopyFrom(c.rng(0)); }, "7 streams");
  channel([](pb::ChannelState& c) { c.mutable_rng(5)->add_s(1); }, "5 words");
}

TEST_F(CheckpointFiles, BadRunStatesAreRefusedNamingTheFile) {
  const Rendezvous& env = env_;
  pb::RunState good;
  auto* p = good.add_policies();
  p->set_bits(1);
  for (int x = 0; x < env.num_cells(); ++x) p->add_code(static_cast<unsigned>(x % 2));
  p->set_received_codes(2);
  for (int k = 0; k < env.num_cells() * 2; ++k) p->add_action(static_cast<unsigned>(k % 5));
  good.set_settings_version(2);
  good.set_budget(1);
  good.set_erasure(0.1);
  good.set_settings_request_id(0x5a1c);
  auto* d = good.add_done();
  d->set_purpose(5);
  d->set_lane_steps(100);
  for (int k = 0; k < 2 * env.num_cells(); ++k) d->add_visits(1.0);
  auto* t = d->add_tables();
  t->set_agent(1);
  for (int k = 0; k < 10; ++k) t->add_q(0.5), t->add_visits(2.0);
  auto read = [&](const std::string& bytes, bool stamp, const std::string& want) {
    fs::remove_all(dir_);
    CheckpointStore store(dir_.string(), "agent1");
    store.Write(run_, good_checkpoint());
    if (stamp) {
      pb::RunState s = Parse<pb::RunState>(bytes);
      store.WriteRun(run_, s);
    } else {
      Spit(store.RunPath(), bytes);
    }
    const auto before = Contents(dir_);
    ++Tried()["run state"];
    std::string what = "accepted";
    try {
      store.ReadRun(run_, [&](const pb::RunState& s) { CheckRunState(s, env); });
    } catch (const InputError& e) {
      what = e.what();
    }
    if (want == "ok")
      EXPECT_EQ(what, "accepted");
    else
      ExpectNamed(what, store.RunPath(), want, "run state (" + want + ")");
    EXPECT_EQ(Contents(dir_), before);
  };
  read(Bytes(good), true, "ok");
  pb::RunState stamped = good;
  stamped.set_format_version(kCheckpointFormat);
  stamped.set_process("agent1");
  stamped.set_run_id(run_.run_id);
  stamped.set_seed(run_.seed);
  stamped.set_config(run_.config);
  const std::string bytes = Bytes(stamped);
  for (std::size_t n : Cuts(bytes.size())) read(bytes.substr(0, n), false, "");
  read(Bytes(good_checkpoint()), false, "");
  read(Garbage(300, 8), false, "");
  auto with = [&](const std::function<void(pb::RunState&)>& f, const std::string& want) {
    pb::RunState s = stamped;
    f(s);
    read(Bytes(s), false, want);
  };
  with([](pb::RunState& s) { s.set_format_version(1); }, "format version 1");
  with([](pb::RunState& s) { s.set_run_id(99); }, "of run 99");
  with([](pb::RunState& s) { s.set_process("channel"); }, "written by 'channel'");
  with([](pb::RunState& s) { s.mutable_policies(0)->set_code(2, 2); }, "code 2, outside 0..1");
  with([](pb::RunState& s) { s.mutable_policies(0)->add_code(0); }, "17 cells");
  with([](pb::RunState& s) { s.mutable_policies(0)->set_bits(40); }, "bits 40");
  with([](pb::RunState& s) { s.mutable_policies(0)->set_action(7, 5); }, "action 5 at 7");
  with([](pb::RunState& s) { s.mutable_policies(0)->set_received_codes(0); }, "0 received codes");
  with([](pb::RunState& s) { s.mutable_policies(0)->set_received_codes(4); }, "actions");
  with([](pb::RunState& s) { s.mutable_policies(0)->mutable_action()->RemoveLast(); },
       "31 actions");
  with([](pb::RunState& s) { s.add_policies()->CopyFrom(s.policies(0)); }, "two policies of B = 1");
  with([](pb::RunState& s) { s.mutable_policies(0)->add_widths(1); },
       "one width in 0..16 per agent");
  with(
      [](pb::RunState& s) {
        for (unsigned w : {2u, 2u}) s.mutable_policies(0)->add_widths(w);  // its own B = 1 missing
      },
      "its own among them");
  with(
      [](pb::RunState& s) {  // one width for all, given once per sender: the same policy twice
        s.add_policies()->CopyFrom(s.policies(0));
        for (unsigned w : {1u, 1u}) s.mutable_policies(1)->add_widths(w);
      },
      "two policies of B = 1 (widths 1,1)");
  with([](pb::RunState& s) { s.set_budget(31); }, "channel budget 31");
  with([](pb::RunState& s) { s.set_erasure(kNaN); }, "erasure");
  with([](pb::RunState& s) { s.set_flip(1.5); }, "flip probability 1.5");
  with(
      [](pb::RunState& s) {
        s.set_settings_version(0);
        s.set_settings_request_id(0x5a1c);
      },
      "a settings request id without settings");
  // Budgets per sender: one per agent of the task, each in range, `budget` their smallest.
  with(
      [](pb::RunState& s) {
        s.add_sender_budgets(1);
        s.add_sender_budgets(2);
      },
      "ok");
  with([](pb::RunState& s) { s.add_sender_budgets(1); }, "1 budgets per sender for a team of 2");
  with(
      [](pb::RunState& s) {
        s.add_sender_budgets(1);
        s.add_sender_budgets(31);
      },
      "channel budget of agent 2, 31");
  with(
      [](pb::RunState& s) {
        s.add_sender_budgets(2);
        s.add_sender_budgets(3);
      },
      "not the smallest of the budgets per sender");
  with(
      [](pb::RunState& s) {
        s.set_settings_version(0);
        s.set_settings_request_id(0);
        s.add_sender_budgets(1);
        s.add_sender_budgets(2);
      },
      "budgets per sender without settings");
  with([](pb::RunState& s) { s.mutable_done(0)->mutable_tables(0)->set_q(3, kNaN); }, "q[3]");
  with([](pb::RunState& s) { s.mutable_done(0)->mutable_tables(0)->set_visits(3, -1); },
       "visit count 3");
  with([](pb::RunState& s) { s.mutable_done(0)->set_visits(0, kInf); }, "visit count 0");
  with([](pb::RunState& s) { s.mutable_done(0)->mutable_tables(0)->set_agent(3); }, "agent 3");
  with([](pb::RunState& s) { s.mutable_done(0)->set_lane_steps(-1); }, "-1 lane-steps");
  with([](pb::RunState& s) { s.add_done()->CopyFrom(s.done(0)); }, "listed twice");
}

}  // namespace
}  // namespace saic

// libFuzzer targets for the protobuf file readers (core/src/files.cc): SAIC_FILE_KIND names the
// function below (fuzz/CMakeLists.txt). The input is written to a file and read back the way
// the tools read codebooks, Q-tables and results (ReadMessage, then CodebookFromProto for a
// codebook): each either succeeds or raises one InputError whose message starts with the
// file's path. Any other exception, a crash or undefined behaviour is a finding.
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "saic/check.h"
#include "saic/codebook.h"
#include "saic/environment.h"
#include "saic/files.h"

namespace {

[[noreturn]] void Finding(const std::string& what) {
  std::fprintf(stderr, "file reader: %s\n", what.c_str());
  std::abort();
}

// One file per fuzzing process (libFuzzer's -jobs run several).
const std::string& Path() {
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("saic_fuzz_" + std::to_string(::getpid()) + ".pb"))
          .string();
  return path;
}

void Write(const std::uint8_t* data, std::size_t size) {
  std::ofstream out(Path(), std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) Finding("cannot write " + Path());
}

// Runs `read`; an InputError must name the file, anything else thrown is a finding.
template <class F>
bool Reads(F&& read) {
  try {
    read();
    return true;
  } catch (const saic::InputError& e) {
    const std::string msg = e.what();
    if (msg.rfind(Path() + ":", 0) != 0) Finding("the error does not name the file: \"" + msg + "\"");
    if (msg.find('\n') != std::string::npos) Finding("the error is not one line: \"" + msg + "\"");
    return false;
  } catch (const std::exception& e) {
    Finding(std::string("an exception other than InputError: ") + e.what());
  }
}

// A codebook file, checked against the run it claims (grid and goal, when they make a task) and
// against the default 8x8 task with goal 22.
[[maybe_unused]] void Codebook() {
  saic::pb::Codebook m;
  if (!Reads([&] { saic::ReadMessage(Path(), &m); })) return;
  saic::EnvironmentParams claimed;
  claimed.grid = static_cast<int>(std::min(m.grid(), 1000u));
  claimed.goal = static_cast<int>(std::min(m.goal(), 1000000u));
  for (const saic::EnvironmentParams& ep : {saic::EnvironmentParams{}, claimed}) {
    if (ep.grid < 2 || ep.grid > 64 || ep.goal < 1 || ep.goal > ep.grid * ep.grid) continue;
    const saic::Rendezvous env(ep);
    saic::Codebook cb;
    if (!Reads([&] { cb = saic::CodebookFromProto(m, env, Path()); })) continue;
    try {  // what was accepted is a codebook the core can use
      saic::Validate(cb, env);
      for (int cell = 0; cell < env.num_cells(); ++cell)
        if (cb.Encode(cell) < 0 || cb.Encode(cell) >= cb.num_codes()) Finding("a code out of range");
    } catch (const std::exception& e) {
      Finding(std::string("accepted, yet the core rejects it: ") + e.what());
    }
  }
}

[[maybe_unused]] void QTable() {
  saic::pb::QTable t;
  Reads([&] { saic::ReadMessage(Path(), &t); });
}

[[maybe_unused]] void Result() {
  saic::pb::Result r;
  Reads([&] { saic::ReadMessage(Path(), &r); });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Write(data, size);
  SAIC_FILE_KIND();
  return 0;
}

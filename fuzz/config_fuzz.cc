// libFuzzer target for the text-format config parser (saic::ParseConfig, core/src/files.cc):
// any text either parses into parameters the core accepts, or raises one InputError whose
// message starts with the file's name ("name:line:col: field: what"). Any other exception, a
// crash or undefined behaviour is a finding.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "saic/check.h"
#include "saic/files.h"

namespace {

constexpr const char* kName = "fuzz.pbtxt";

[[noreturn]] void Finding(const std::string& what) {
  std::fprintf(stderr, "config parser: %s\n", what.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  saic::ExperimentParams p;
  try {
    p = saic::ParseConfig(text, kName);
  } catch (const saic::InputError& e) {
    const std::string msg = e.what();
    if (msg.rfind(std::string(kName) + ":", 0) != 0 || msg.size() <= std::string(kName).size() + 1)
      Finding("the error does not name the file: \"" + msg + "\"");
    if (msg.find('\n') != std::string::npos) Finding("the error is not one line: \"" + msg + "\"");
    return 0;
  } catch (const std::exception& e) {
    Finding(std::string("an exception other than InputError: ") + e.what());
  }
  try {  // what parsed is what the core accepts
    saic::Validate(p);
  } catch (const std::exception& e) {
    Finding(std::string("accepted, yet the core rejects it: ") + e.what());
  }
  return 0;
}

#include "plot.h"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <filesystem>

#include "saic/files.h"

namespace saic::lab {

std::string GpQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

bool RunGnuplot(const std::string& png_path, const std::string& script, const std::string& size) {
  namespace fs = std::filesystem;
  fs::path gp(png_path);
  gp.replace_extension(".gp");
  const fs::path tmp_png = TemporaryPath(png_path);  // gnuplot writes it, CommitFile moves it
  WriteFileAtomically(gp.string(), "set terminal pngcairo size " + size +
                                       " font 'Sans,11'\nset output " + GpQuote(tmp_png.string()) +
                                       "\n" + script);
  const std::string cmd = "gnuplot " + GpQuote(gp.string()) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    spdlog::warn(
        "gnuplot failed on {} (exit {}); is gnuplot-nox installed? The data files are kept",
        gp.string(), rc);
    return false;
  }
  try {
    CommitFile(tmp_png.string(), png_path);
  } catch (const InputError& e) {
    spdlog::warn("cannot move {} into place: {}", png_path, e.what());
    return false;
  }
  return true;
}

}  // namespace saic::lab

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
  std::string tmp_name(".");
  tmp_name.append(fs::path(png_path).filename().string()).append(".tmp.png");
  const fs::path tmp_png = fs::path(png_path).parent_path() / tmp_name;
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
  std::error_code ec;
  fs::rename(tmp_png, png_path, ec);
  if (ec) {
    spdlog::warn("cannot move {} into place: {}", png_path, ec.message());
    return false;
  }
  return true;
}

}  // namespace saic::lab

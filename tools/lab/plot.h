// PNG figures through gnuplot (gnuplot-nox, pngcairo terminal): each figure is a data file and
// a script written beside the PNG, so a person can re-run or restyle it.
#pragma once

#include <string>

namespace saic::lab {

// Writes `script` to <png without .png>.gp and runs gnuplot on it. Returns false (and logs why)
// when gnuplot is missing or fails; the data files stay.
bool RunGnuplot(const std::string& png_path, const std::string& script,
                const std::string& size = "1000,650");

// Quotes a path for a gnuplot string.
std::string GpQuote(const std::string& s);

}  // namespace saic::lab

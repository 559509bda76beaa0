#include "saic/codebook.h"

#include <set>
#include <sstream>

#include "saic/check.h"

namespace saic {

int CeilLog2(int n) {
  int b = 0;
  while ((1 << b) < n) ++b;
  return b;
}

int Codebook::NumUsed() const {
  return static_cast<int>(std::set<int>(code.begin(), code.end()).size());
}

Codebook FullInformationCodebook(const Rendezvous& env) {
  Codebook cb;
  cb.bits = CeilLog2(env.num_cells());
  cb.code.resize(static_cast<std::size_t>(env.num_cells()));
  for (int c = 0; c < env.num_cells(); ++c) cb.code[c] = c;
  return cb;
}

Codebook NoCommunicationCodebook(const Rendezvous& env) {
  Codebook cb;
  cb.bits = 0;
  cb.code.assign(static_cast<std::size_t>(env.num_cells()), 0);
  return cb;
}

void Validate(const Codebook& cb, const Rendezvous& env) {
  std::ostringstream err;
  if (cb.bits < 0 || cb.bits > kMaxCodeBits)
    err << "bits " << cb.bits << " is outside 0.." << kMaxCodeBits;
  else if (static_cast<int>(cb.code.size()) != env.num_cells())
    err << "the codebook has " << cb.code.size() << " cells, the " << env.grid() << "x"
        << env.grid() << " grid has " << env.num_cells();
  else
    for (int c = 0; c < env.num_cells(); ++c)
      if (cb.code[c] < 0 || cb.code[c] >= cb.num_codes()) {
        err << "cell " << c + 1 << " has code " << cb.code[c] << ", outside 0.."
            << cb.num_codes() - 1;
        break;
      }
  if (!err.str().empty()) throw InputError(err.str());
}

std::string CodebookMap(const Rendezvous& env, const Codebook& cb) {
  std::ostringstream os;
  const int n = env.grid();
  const int width = cb.num_codes() > 10 ? 3 : 2;
  for (int y = n - 1; y >= 0; --y) {
    os << (y + 1 < 10 ? " " : "") << y + 1 << " |";
    for (int x = 0; x < n; ++x) {
      const int c = x + n * y;
      std::string s = c == env.goal() ? "G" : std::to_string(cb.code[c]);
      os << std::string(static_cast<std::size_t>(width) - s.size(), ' ') << s;
    }
    os << "\n";
  }
  os << "   +" << std::string(static_cast<std::size_t>(width * n), '-') << "\n    ";
  for (int x = 0; x < n; ++x) {
    std::string s = std::to_string(x + 1);
    os << std::string(static_cast<std::size_t>(width) - s.size(), ' ') << s;
  }
  os << "\n";
  return os.str();
}

}  // namespace saic

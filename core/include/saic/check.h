// Always-on invariant checks for the core (OpenSpiel's SPIEL_CHECK style).
//
// Error policy of the core: a broken invariant is a programming error and throws
// saic::CheckError with the expression and the values involved, in release builds too.
// Bad input from outside (files, command lines) is reported by the loaders with
// saic::InputError, which names the file, line and field.
#pragma once

#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace saic {

class CheckError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// Bad input from outside the program: a file, a command line, a sample from the wire.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A string from outside (a file's field, a sample's) as an error message may show it: in single
// quotes, on one line, printable ASCII kept and every other byte as \xNN, at most 64 bytes of
// it (then "..."). An error stays one readable line whatever the input holds.
inline std::string Shown(std::string_view s) {
  constexpr std::size_t kMax = 64;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < kMax; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\' && c != '\'') {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  out += s.size() > kMax ? "'..." : "'";
  return out;
}

namespace detail {
[[noreturn]] inline void CheckFailed(const char* file, int line, const std::string& what) {
  std::ostringstream os;
  os << file << ":" << line << ": check failed: " << what;
  throw CheckError(os.str());
}
template <class A, class B>
std::string CmpMessage(const char* ea, const char* op, const char* eb, const A& a, const B& b) {
  std::ostringstream os;
  os << ea << " " << op << " " << eb << " (" << a << " vs " << b << ")";
  return os.str();
}
}  // namespace detail

}  // namespace saic

#define SAIC_CHECK(cond)                                                 \
  do {                                                                   \
    if (!(cond)) ::saic::detail::CheckFailed(__FILE__, __LINE__, #cond); \
  } while (0)

#define SAIC_CHECK_OP(a, op, b)                                                               \
  do {                                                                                        \
    const auto& saic_a_ = (a);                                                                \
    const auto& saic_b_ = (b);                                                                \
    if (!(saic_a_ op saic_b_))                                                                \
      ::saic::detail::CheckFailed(__FILE__, __LINE__,                                         \
                                  ::saic::detail::CmpMessage(#a, #op, #b, saic_a_, saic_b_)); \
  } while (0)

#define SAIC_CHECK_EQ(a, b) SAIC_CHECK_OP(a, ==, b)
#define SAIC_CHECK_NE(a, b) SAIC_CHECK_OP(a, !=, b)
#define SAIC_CHECK_LT(a, b) SAIC_CHECK_OP(a, <, b)
#define SAIC_CHECK_LE(a, b) SAIC_CHECK_OP(a, <=, b)
#define SAIC_CHECK_GT(a, b) SAIC_CHECK_OP(a, >, b)
#define SAIC_CHECK_GE(a, b) SAIC_CHECK_OP(a, >=, b)

#pragma once
// Number formatting for the command line's tables and reports.
#include <cstdio>
#include <string>

namespace ftstune {

inline std::string sci(double x, int digits = 4) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*e", digits, x);
  return b;
}
inline std::string fixed(double x, int digits = 3) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}
/// printf's %g (6 significant digits, trailing zeros dropped).
inline std::string gen(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}
/// Round-trip precision (17 significant digits).
inline std::string g17(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
/// Readable precision (10 significant digits).
inline std::string g10(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}

}  // namespace ftstune

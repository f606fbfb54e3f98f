// trajectory = "csv" (src/trajectory_csv.hpp).
#include "src/trajectory_csv.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <vector>

#include "src/atomic_file.hpp"
#include "src/schema.hpp"

namespace ftstune {

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

}  // namespace

std::string read_trajectory_csv(const std::string& path, const std::string& shown, Reference& r) {
  std::string text;
  if (std::string why = read_file_reason(path, text, kMaxTrajectoryCsvBytes); !why.empty())
    return shown + ": " + why;
  std::istringstream in(text);
  std::string line;
  long number = 0;
  auto at = [&](long n, const std::string& rule) { return shown + ":" + std::to_string(n) + ": " + rule; };
  if (!std::getline(in, line)) return at(0, "is empty (needs a header t,x,y,z[,yaw] and at least 2 rows)");
  ++number;
  const std::vector<std::string> header = fields(line);
  const bool with_yaw = header == std::vector<std::string>{"t", "x", "y", "z", "yaw"};
  if (!with_yaw && header != std::vector<std::string>{"t", "x", "y", "z"})
    return at(1, "the header must be t,x,y,z or t,x,y,z,yaw (got \"" + shorten(trim(line)) + "\")");
  std::vector<Vec3d> points;
  std::vector<double> times, yaws;
  while (std::getline(in, line)) {
    ++number;
    if (trim(line).empty()) continue;
    if (static_cast<long>(times.size()) >= kMaxTrajectoryCsvRows)
      return at(number, "more than " + std::to_string(kMaxTrajectoryCsvRows) + " rows");
    const std::vector<std::string> f = fields(line);
    if (f.size() != header.size())
      return at(number, std::to_string(f.size()) + " fields, the header has " + std::to_string(header.size()));
    double x[5];
    for (size_t i = 0; i < f.size(); ++i) {
      const char* b = f[i].data();
      const char* e = b + f[i].size();
      if (!f[i].empty() && *b == '+') ++b;  // from_chars takes no leading '+'
      const auto res = std::from_chars(b, e, x[i]);
      if (f[i].empty() || res.ec != std::errc() || res.ptr != e)
        return at(number, header[i] + " is not a number (got \"" + shorten(f[i]) + "\")");
      if (!std::isfinite(x[i])) return at(number, header[i] + " must be finite (got " + shorten(f[i]) + ")");
    }
    if (times.empty() && x[0] != 0.0)
      return at(number, "the first t must be 0 (got " + short_number(x[0]) + "): shift the times");
    if (!times.empty() && !(x[0] > times.back()))
      return at(number, "t must increase strictly (" + short_number(x[0]) + " after " + short_number(times.back()) + ")");
    times.push_back(x[0]);
    points.emplace_back(x[1], x[2], x[3]);
    if (with_yaw) yaws.push_back(x[4]);
  }
  if (times.size() < 2) return at(number, "needs at least 2 rows (got " + std::to_string(times.size()) + ")");
  r.times = std::move(times);
  r.waypoints = std::move(points);
  r.yaws = unwrap_angles(std::move(yaws));
  return "";
}

}  // namespace ftstune

// Steps the C++ API (ftstune/controller.hpp) along a trajectory `ftstune simulate` wrote, reading
// each row's b, v, R, Ω, and requires every row's f and tau bit for bit.
//   replay_cpp PROBLEM TRAJECTORY_CSV [discrete|continuous] [section.key=value ...]
// Exit 0: every row matches; 1: a mismatch or a failed step (printed).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ftstune/controller.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: replay_cpp PROBLEM TRAJECTORY_CSV [discrete|continuous] [section.key=value ...]\n";
    return 2;
  }
  using namespace ftstune::embed;
  const Scheme scheme = argc > 3 && std::string(argv[3]) == "continuous" ? Scheme::continuous : Scheme::discrete;
  std::vector<std::string> sets(argv + std::min(argc, 4), argv + argc);
  try {
    Controller c(argv[1], sets, scheme);
    std::ifstream in(argv[2]);
    std::string line;
    if (!std::getline(in, line)) return 1;
    std::map<std::string, size_t> col;
    {
      std::istringstream h(line);
      std::string name;
      for (size_t i = 0; std::getline(h, name, ','); ++i) col[name] = i;
    }
    const auto at = [&](const std::vector<double>& row, const char* name) { return row.at(col.at(name)); };
    long k = 0, mismatches = 0;
    for (; std::getline(in, line); ++k) {
      std::vector<double> row;
      for (const char* p = line.c_str();;) {
        char* end;
        row.push_back(std::strtod(p, &end));
        if (*end != ',') break;
        p = end + 1;
      }
      State x;
      const char* axes[] = {"x", "y", "z"};
      for (size_t i = 0; i < 3; ++i) {
        x.b[i] = at(row, ("b_" + std::string(axes[i])).c_str());
        x.v[i] = at(row, ("v_" + std::string(axes[i])).c_str());
        x.Omega[i] = at(row, ("Omega_" + std::string(axes[i])).c_str());
        for (size_t j = 0; j < 3; ++j) x.R[3 * i + j] = at(row, ("R_" + std::to_string(i + 1) + std::to_string(j + 1)).c_str());
      }
      Command u;
      if (const StepStatus s = c.step(k, x, u); s != StepStatus::ok) {
        std::cerr << "replay_cpp: step " << k << ": status " << static_cast<int>(s) << ": " << c.error() << "\n";
        return 1;
      }
      const double got[4] = {u.f, u.tau[0], u.tau[1], u.tau[2]};
      const double want[4] = {at(row, "f"), at(row, "tau_x"), at(row, "tau_y"), at(row, "tau_z")};
      if (std::memcmp(got, want, sizeof got) != 0 && mismatches++ < 5)
        std::fprintf(stderr, "replay_cpp: step %ld: f, tau = %.17g %.17g %.17g %.17g, the trajectory's %.17g %.17g %.17g %.17g\n",
                     k, got[0], got[1], got[2], got[3], want[0], want[1], want[2], want[3]);
    }
    if (k == 0 || mismatches) {
      std::cerr << "replay_cpp: " << mismatches << " of " << k << " rows differ\n";
      return 1;
    }
    std::printf("replay_cpp: %ld rows, f and tau bit for bit (%s scheme)\n", k,
                scheme == Scheme::discrete ? "discrete" : "continuous");
  } catch (const Error& e) {
    std::cerr << "replay_cpp: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

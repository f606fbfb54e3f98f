#include "cli/paper_table.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ftstune {

std::vector<PaperRow> read_table1(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the paper's Table 1 data");
  std::vector<PaperRow> rows;
  std::string line;
  std::getline(in, line);  // header: scheme,dt,tf,dV_max
  long lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    PaperRow r;
    std::string dt, tf, dv;
    if (!std::getline(ss, r.scheme, ',') || !std::getline(ss, dt, ',') || !std::getline(ss, tf, ',') ||
        !std::getline(ss, dv, ','))
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": expected scheme,dt,tf,dV_max");
    try {
      r.dt = std::stod(dt);
      r.tf = std::stod(tf);
      r.dV_max = std::stod(dv);
    } catch (const std::exception&) {
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": dt, tf, dV_max must be numbers");
    }
    rows.push_back(r);
  }
  return rows;
}

const PaperRow* find_paper_row(const std::vector<PaperRow>& t, Scheme s, double dt, double tf) {
  for (const auto& r : t)
    if (r.scheme == to_string(s) && std::fabs(r.dt - dt) < 1e-12 && std::fabs(r.tf - tf) < 1e-9) return &r;
  return nullptr;
}

bool is_paper_study(const Problem& base, const std::vector<PaperRow>& table) {
  if (base.scenario.reference.kind != TrajectoryKind::helix) return false;
  for (const TimeGrid& g : base.scenario.study)
    for (Scheme s : {Scheme::discrete, Scheme::continuous})
      if (find_paper_row(table, s, g.dt, g.tf)) return true;
  return false;
}

}  // namespace ftstune

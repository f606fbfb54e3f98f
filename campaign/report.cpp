#include "campaign/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "campaign/stats.hpp"
#include "src/atomic_file.hpp"
#include "src/errors.hpp"
#include "src/problem_io.hpp"

namespace ftstune::campaign {
namespace fs = std::filesystem;

namespace {

/// The upper end of a vector perturbation's norm: the box's corner, the ball's radius, or
/// 4 σ (a Gaussian's larger norms fall in the last bin).
double norm_range(const VectorDistribution& d) {
  switch (d.kind) {
    case VectorKind::box: return d.half_width.norm();
    case VectorKind::ball: return d.radius;
    case VectorKind::gaussian: return 4 * d.sigma.norm();
    case VectorKind::none: break;
  }
  return 0;
}

std::size_t worst_figure(WorstBy by) {
  switch (by) {
    case WorstBy::final_position_error: return kFinalPositionError;
    case WorstBy::final_attitude_error: return kFinalAttitudeError;
    case WorstBy::settling_time: return kSettlingTime;
    case WorstBy::dV_max: return kDVMax;
  }
  return kFinalPositionError;
}

int column(const CampaignModel& m, const std::string& name) {
  const auto& n = m.value_names();
  return static_cast<int>(std::find(n.begin(), n.end(), name) - n.begin());
}

}  // namespace

bool worse(const CampaignReport::Worst& a, const CampaignReport::Worst& b) {
  const bool fa = a.fail_bits != 0, fb = b.fail_bits != 0;
  if (fa != fb) return fa;
  const bool na = std::isnan(a.key), nb = std::isnan(b.key);
  if (na != nb) return na;
  if (!na && a.key != b.key) return a.key > b.key;
  return a.index < b.index;
}

CampaignReport::CampaignReport(const CampaignModel& model, std::vector<std::string> header)
    : model_(model), header_(std::move(header)) {
  const CampaignSettings& s = model.settings();
  auto scalar = [&](const std::string& name, const std::string& label, double lo, double hi) {
    const int c = column(model, name);
    axes_.push_back({name, label, lo, hi, [c](const SampleDraw& d) { return d.values[c]; }});
  };
  auto norm = [&](const VectorDistribution& d, const std::string& name, const std::string& label) {
    if (d.kind == VectorKind::none) return;
    const int c = column(model, name + "_x");
    axes_.push_back({name + "_norm", label, 0, norm_range(d),
                     [c](const SampleDraw& x) { return Vec3d(x.values[c], x.values[c + 1], x.values[c + 2]).norm(); }});
  };
  if (s.attitude.kind != AttitudeKind::none)
    scalar("attitude_angle", "initial attitude error angle (rad)", 0,
           s.attitude.kind == AttitudeKind::so3 ? M_PI : s.attitude.max_angle);
  norm(s.angular_velocity, "angular_velocity", "|initial angular velocity perturbation| (rad/s)");
  norm(s.position, "position", "|initial position perturbation| (m)");
  norm(s.velocity, "velocity", "|initial velocity perturbation| (m/s)");
  if (s.vehicle.samples_mass()) scalar("mass_factor", "vehicle mass / nominal", s.vehicle.mass[0], s.vehicle.mass[1]);
  if (s.vehicle.samples_inertia()) {
    if (s.vehicle.inertia_mode == InertiaMode::common)
      scalar("inertia_factor", "vehicle inertia / nominal", s.vehicle.inertia[0], s.vehicle.inertia[1]);
    else
      for (const char* axis : {"x", "y", "z"})
        scalar(std::string("inertia_factor_") + axis, std::string("inertia factor about ") + axis, s.vehicle.inertia[0],
               s.vehicle.inertia[1]);
  }
  for (const auto& [dist, name, unit] : {std::tuple<const DisturbanceDistribution&, std::string, std::string>{
                                             s.force, "force", "N"},
                                         {s.torque, "torque", "N m"}}) {
    if (dist.kind == DisturbanceKind::none) continue;
    scalar(name + "_magnitude", name + " disturbance magnitude (" + unit + ")", dist.magnitude[0], dist.magnitude[1]);
    if (dist.kind == DisturbanceKind::sinusoidal)
      scalar(name + "_omega", name + " disturbance frequency (rad/s)", dist.omega[0], dist.omega[1]);
  }
  if (s.grids.size() > 1) {
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (const TimeGrid& g : s.grids) lo = std::min(lo, g.dt), hi = std::max(hi, g.dt);
    scalar("dt", "time step dt (s)", lo, hi);
  }
  samples_.assign(axes_.size(), std::vector<std::uint64_t>(kBins, 0));
  failures_ = samples_;
}

void CampaignReport::add(std::uint64_t index, const exec::Record& record) {
  if (model_.settings().worst > 0) {
    const double key = record.figures[worst_figure(model_.settings().worst_by)];
    worst_.push_back({index, record.fail_bits, key});
    const std::size_t k = static_cast<std::size_t>(model_.settings().worst);
    if (worst_.size() > 4 * k + 64) {
      std::nth_element(worst_.begin(), worst_.begin() + static_cast<long>(k), worst_.end(), worse);
      worst_.resize(k);
    }
  }
  if (axes_.empty()) return;
  const SampleDraw d = model_.draw(index);  // a pure function of (seed, index): cheaper than storing
  for (std::size_t a = 0; a < axes_.size(); ++a) {
    const FailureAxis& ax = axes_[a];
    const double x = ax.value(d), width = ax.hi - ax.lo;
    int bin = width > 0 ? static_cast<int>(std::floor((x - ax.lo) / width * kBins)) : 0;
    bin = std::clamp(bin, 0, kBins - 1);
    ++samples_[a][bin];
    failures_[a][bin] += record.fail_bits ? 1 : 0;
  }
}

std::vector<CampaignReport::Worst> CampaignReport::worst() const {
  std::vector<Worst> w = worst_;
  std::sort(w.begin(), w.end(), worse);
  if (w.size() > static_cast<std::size_t>(model_.settings().worst)) w.resize(static_cast<std::size_t>(model_.settings().worst));
  return w;
}

void CampaignReport::write(const std::string& dir, const CampaignSummary& summary, bool durable) const {
  const CampaignSettings& s = model_.settings();
  std::error_code ec;
  const fs::path worst_dir = fs::path(dir) / "worst", data_dir = fs::path(dir) / "figures" / "data";
  // what an earlier finalisation wrote goes (a resume may list other worst samples): exactly
  // the files its worst/index.csv names, index.csv, cdf.csv and this campaign's failures_*.csv.
  // Any other file stays, whatever its name: never delete what the tool did not write
  {
    std::error_code e;
    std::string old_index;
    if (try_read_file((worst_dir / "index.csv").string(), old_index, 1 << 24)) {
      std::istringstream in(old_index);
      std::string line;
      std::getline(in, line);  // the header
      while (std::getline(in, line)) {
        unsigned long rank = 0;
        unsigned long long index = 0;
        if (std::sscanf(line.c_str(), "%lu,%llu,", &rank, &index) != 2) continue;
        char name[64];
        std::snprintf(name, sizeof name, "rank-%02lu-sample-%llu.toml", rank, index);
        fs::remove(worst_dir / name, e);
      }
      fs::remove(worst_dir / "index.csv", e);
    }
    fs::remove(data_dir / "cdf.csv", e);
    for (const FailureAxis& ax : axes_) fs::remove(data_dir / ("failures_" + ax.name + ".csv"), e);
  }
  fs::create_directories(worst_dir, ec);
  if (!ec) fs::create_directories(data_dir, ec);
  if (ec) throw FileError("cannot create " + worst_dir.string() + " and " + data_dir.string() + ": " + ec.message());
  auto failed_names = [this](std::uint64_t bits) {
    std::string out;
    for (std::size_t c = 0; c < model_.criteria().size(); ++c)
      if ((bits >> c) & 1) out += (out.empty() ? "" : " ") + model_.criteria()[c];
    return out.empty() ? std::string("none") : out;
  };
  // the worst samples, as problem files that simulate replays
  const std::string by = ftstune::to_string(s.worst_by);
  std::string index_csv = "rank,index,seed,failed," + by + "\n";
  const std::vector<Worst> worst = this->worst();
  for (std::size_t r = 0; r < worst.size(); ++r) {
    const SampleDraw d = model_.draw(worst[r].index);
    char name[64];
    std::snprintf(name, sizeof name, "rank-%02zu-sample-%llu.toml", r + 1, static_cast<unsigned long long>(d.index));
    std::vector<std::string> header = header_;
    header.push_back("sample " + std::to_string(d.index) + " (sample seed " + std::to_string(d.seed) + ", campaign seed " +
                     std::to_string(s.seed) + "): rank " + std::to_string(r + 1) + " of the " +
                     std::to_string(worst.size()) + " worst by " + by + " = " + csv_number(worst[r].key));
    header.push_back("failed: " + failed_names(worst[r].fail_bits));
    header.push_back("replay: ftstune simulate THIS_FILE --scheme " + std::string(ftstune::to_string(s.scheme)) +
                     (s.plant == CampaignPlant::cvode ? " --plant cvode" : "") + " --out DIR");
    write_file_atomic((worst_dir / name).string(), problem_to_toml(d.problem, header), durable);
    index_csv += std::to_string(r + 1) + "," + std::to_string(d.index) + "," + std::to_string(d.seed) + "," +
                 failed_names(worst[r].fail_bits) + "," + csv_number(worst[r].key) + "\n";
  }
  write_file_atomic((worst_dir / "index.csv").string(), index_csv, durable);
  // the quantile functions (the CDFs turned sideways)
  std::string cdf = "level";
  for (const auto& f : CampaignModel::figure_names()) cdf += "," + f;
  cdf += "\n";
  for (std::size_t i = 0; i < summary.cdf_levels.size(); ++i) {
    cdf += csv_number(summary.cdf_levels[i]);
    for (std::size_t f = 0; f < summary.cdf.size(); ++f) cdf += "," + csv_number(summary.cdf[f][i]);
    cdf += "\n";
  }
  write_file_atomic((data_dir / "cdf.csv").string(), cdf, durable);
  // failures over each sampled parameter
  for (std::size_t a = 0; a < axes_.size(); ++a) {
    const FailureAxis& ax = axes_[a];
    std::string t = "lo,hi,mid,samples,failures,fraction,lower,upper\n";
    for (int b = 0; b < kBins; ++b) {
      const double lo = ax.lo + (ax.hi - ax.lo) * b / kBins, hi = ax.lo + (ax.hi - ax.lo) * (b + 1) / kBins;
      const std::uint64_t n = samples_[a][b], k = failures_[a][b];
      t += csv_number(lo) + "," + csv_number(hi) + "," + csv_number(0.5 * (lo + hi)) + "," + std::to_string(n) + "," +
           std::to_string(k);
      if (n > 0) {
        const ProportionInterval p = clopper_pearson(k, n, s.confidence);
        t += "," + csv_number(p.estimate) + "," + csv_number(p.lower) + "," + csv_number(p.upper) + "\n";
      } else {
        t += ",NaN,NaN,NaN\n";
      }
    }
    write_file_atomic((data_dir / ("failures_" + ax.name + ".csv")).string(), t, durable);
  }
}

Finisher CampaignReport::finisher(bool durable) {
  Finisher f;
  f.record = [this](std::uint64_t index, const exec::Record& r) { add(index, r); };
  f.write = [this, durable](const std::string& dir, const CampaignSummary& summary) { write(dir, summary, durable); };
  return f;
}

}  // namespace ftstune::campaign

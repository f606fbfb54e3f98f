#include "verify/margins.hpp"
#include "src/errors.hpp"

#include <cmath>
#include <functional>
#include <stdexcept>

#include "src/cvode_plant.hpp"
#include "src/interrupt.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "src/thread_pool.hpp"

namespace ftstune {

bool tracks(const Problem& pb, const MarginSettings& s, double* error) {
  throw_if_interrupted("the margin search");
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  CvodeStats st;
  const RolloutResult res = s.cvode ? rollout_cvode(pb, s.scheme, CvodeMode::sampled, ws, st) : rollout(pb, s.scheme, ws);
  if (error) *error = res.rows > 0 ? (ws.rows[res.rows - 1].b - ws.rows[res.rows - 1].bd).norm() : NAN;
  if (!res.ok()) return false;
  const long from = position_settled_from(ws, res.rows, s.tol);
  return from >= 0 && from <= static_cast<long>(std::floor((1 - s.tail) * (res.rows - 1)));
}

namespace {

struct Search {
  std::string deviation, unit;
  double nominal, end;                          // the search runs from nominal towards end
  bool integer;                                 // whole steps, scanned one by one
  std::function<Problem(double)> at;            // the problem at one value of the parameter
};

Margin run_search(const Search& q, const MarginSettings& s) {
  Margin m;
  m.deviation = q.deviation;
  m.unit = q.unit;
  m.nominal = q.nominal;
  double good = q.nominal, bad = q.end;
  if (q.integer) {
    for (double d = q.nominal + 1; d <= q.end; ++d) {
      if (!tracks(q.at(d), s)) {
        bad = d;
        break;
      }
      good = d;
    }
    m.bounded = good < q.end;
  } else if (tracks(q.at(q.end), s)) {
    good = q.end;
    m.bounded = false;
  } else {
    for (int i = 0; i < s.iterations; ++i) {
      const double mid = 0.5 * (good + bad);
      (tracks(q.at(mid), s) ? good : bad) = mid;
    }
  }
  m.limit = good;
  m.first_failing = bad;
  tracks(q.at(good), s, &m.error_at_limit);
  for (double f : {0.25, 0.5, 0.75}) {  // bisection's assumption, checked
    double v = q.nominal + f * (good - q.nominal);
    if (q.integer) v = std::round(v);
    m.monotone = m.monotone && tracks(q.at(v), s);
  }
  return m;
}

}  // namespace

std::vector<Margin> vehicle_margins(const Problem& pb, const MarginSettings& s) {
  if (!tracks(pb, s))
    throw InputError("the problem's closed loop does not track to " + std::to_string(s.tol) +
                                " m (status, or |b - b_d| over the last part of T): there is no margin to measure");
  const Plant v = pb.vehicle_plant();
  auto with = [&pb](auto change) {
    return [&pb, change](double x) {
      Problem p = pb;
      change(p, x);
      return p;
    };
  };
  const std::vector<Search> searches = {
      {"mass, heavier", "kg", v.m, 4 * v.m, false, with([](Problem& p, double x) { p.vehicle.m = x; })},
      {"mass, lighter", "kg", v.m, 0.25 * v.m, false, with([](Problem& p, double x) { p.vehicle.m = x; })},
      {"inertia, larger (J scaled)", "x J", 1.0, 10.0, false,
       with([v](Problem& p, double x) { p.vehicle.J = x * v.J; })},
      {"inertia, smaller (J scaled)", "x J", 1.0, 0.1, false,
       with([v](Problem& p, double x) { p.vehicle.J = x * v.J; })},
      {"computation delay", "steps", static_cast<double>(pb.vehicle.actuators.delay_steps), 100.0, true,
       with([](Problem& p, double x) { p.vehicle.actuators.delay_steps = static_cast<long>(x); })},
      {"actuator lag motor_tau", "s", pb.vehicle.actuators.motor_tau, 1.0, false,
       with([](Problem& p, double x) { p.vehicle.actuators.motor_tau = x; })},
  };
  std::vector<Margin> out(searches.size());
  ThreadPool pool(s.threads);
  pool.parallel_for(static_cast<int>(searches.size()), [&](int i) { out[i] = run_search(searches[i], s); });
  return out;
}

}  // namespace ftstune

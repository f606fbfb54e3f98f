#include "verify/study.hpp"

#include "src/interrupt.hpp"

#include <chrono>
#include <cstdio>

namespace ftstune {

std::vector<StudyRollout> run_study(const Problem& base, bool quiet) {
  std::vector<StudyRollout> runs;
  const auto t0 = std::chrono::steady_clock::now();
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous})
    for (const TimeGrid& c : base.scenario.study)
      for (Coupling coupling : {Coupling::underactuated, Coupling::fully_actuated}) {
        throw_if_interrupted("the study's rollouts");
        StudyRollout r;
        r.pb = base.on_grid(c);
        r.pb.options.coupling = coupling;
        r.scheme = scheme;
        r.ws.prepare(r.pb);
        r.res = rollout(r.pb, scheme, r.ws);
        r.summary = summarize(r.pb, scheme, r.res, r.ws);
        if (!quiet) {
          const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          std::fprintf(stderr, "[%.2f s] %s %s dt=%g T=%g: %s\n", el, to_string(scheme), to_string(coupling), c.dt, c.tf,
                       to_string(r.res.status));
        }
        runs.push_back(std::move(r));
      }
  return runs;
}

std::vector<StudyVerification> verify_study(const std::vector<StudyRollout>& study, bool cvode, bool quiet,
                                            const AttitudeSampling* sampling) {
  std::vector<StudyVerification> out;
  for (const StudyRollout& r : study) {
    for (const char* plant : {"lgvi", "cvode"}) {
      throw_if_interrupted("the verification of the study");
      StudyVerification v;
      v.run = &r;
      v.plant = plant;
      if (v.plant == "cvode") {
        if (!cvode) continue;
        v.cvode_ws.prepare(r.pb);
        v.res = rollout_cvode(r.pb, r.scheme, CvodeMode::sampled, v.cvode_ws, v.stats);
      } else {
        v.res = r.res;
      }
      v.verify = analyze_run(r.pb, r.scheme, plant, v.res, v.ws());
      if (sampling && sampling->count > 0 && v.plant == "lgvi") v.basin = attitude_basin(r.pb, r.scheme, *sampling);
      if (!quiet)
        std::fprintf(stderr, "[verify] %s %s %s dt=%g done\n", to_string(r.scheme), plant,
                     to_string(r.pb.options.coupling), r.pb.scenario.dt);
      out.push_back(std::move(v));
    }
  }
  return out;
}

}  // namespace ftstune

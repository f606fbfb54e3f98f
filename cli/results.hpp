#pragma once
// What each command computes and the JSON it writes, as functions both the command line
// (cli/cmd_*.cpp) and the Python module (python/) call: one place builds each document, so
// `ftstune simulate`'s summary.json and ftstune.simulate(...).summary cannot differ.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "certify/certify.hpp"
#include "cli/problem_file.hpp"
#include "src/cvode_plant.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "tuning/tuner.hpp"
#include "verify/analysis.hpp"
#include "verify/falsify.hpp"
#include "verify/study.hpp"
#include "verify/tolerance.hpp"

namespace ftstune {

/// The names of `E` a user may give ("discrete | continuous"), for messages.
template <class E>
std::string choices_text() {
  std::string s;
  for (const std::string& c : enum_choices<E>()) s += (s.empty() ? "" : " | ") + c;
  return s;
}

/// One closed loop (ftstune simulate): the rows, the result and summary.json's content.
struct SimulationRun {
  Scheme scheme = Scheme::discrete;
  bool cvode = false;
  CvodeMode mode = CvodeMode::sampled;
  RolloutWorkspace<double> ws;
  RolloutResult res;
  CvodeStats stats;
  RunSummary summary;
  nlohmann::json json;  // summary.json: run_json + plant (+ solver) + the problem record (record_json)
};
/// scheme: discrete | continuous; plant: lgvi | cvode; mode: "" (the problem's cvode.mode),
/// sampled | continuous (cvode only). Bad choices throw UsageError naming the option.
/// Into `r`, whose workspace is prepared only when it does not fit pb (a caller running
/// many simulations reuses it; the result is the same bit for bit). `with_record` false
/// leaves the problem record out of r.json (a caller adding record_json(pb) itself later).
void run_simulation(const Problem& pb, const std::string& scheme, const std::string& plant, const std::string& mode,
                    SimulationRun& r, bool with_record = true);
/// run_simulation in two parts: the rollout into r.ws / r.res (the choices checked as there),
/// then r.summary and r.json from them (a caller wanting the rows first, the summary later).
void run_rollout(const Problem& pb, const std::string& scheme, const std::string& plant, const std::string& mode,
                 SimulationRun& r);
void summarize_simulation(const Problem& pb, SimulationRun& r, bool with_record = true);
inline SimulationRun run_simulation(const Problem& pb, const std::string& scheme, const std::string& plant,
                                    const std::string& mode) {
  SimulationRun r;
  run_simulation(pb, scheme, plant, mode, r);
  return r;
}

/// reproduce --json without the record: {"runs": [...], "table1": path}.
nlohmann::json study_json(const std::vector<StudyRollout>& study);
/// The options of ftstune verify that decide the convergence over SO(3) (Remark 5.1).
struct VerifyRequest {
  int attitudes = 64;  // Haar-uniform initial attitudes per LGVI case (0: none)
  std::int64_t seed = 1;
  double s_max = 0.1, psi_max = 0.5;  // N (81)
  int threads = 0;  // 0: hardware concurrency
};
/// The sampling's settings; UsageError naming --psi-max / --s-max when out of range.
AttitudeSampling attitude_sampling(const VerifyRequest& a);
/// One verified run of verify --json (without its convergence over SO(3)).
nlohmann::json verification_json(const RunVerification& v);
/// The convergence over SO(3) of one LGVI case (verify --json's "convergence_over_SO3").
nlohmann::json basin_json(const AttitudeBasin& b, const AttitudeSampling& s);
/// verify --json without the record: {"runs": [...]}.
nlohmann::json verify_json(const std::vector<StudyVerification>& verified, const AttitudeSampling& sampling);

/// The options of ftstune tune that decide its result and its records.
struct TuneRequest {
  std::string optimizer;  // empty: nlopt:LN_SBPLX, or nlopt:AUGLAG with requirements or a Pareto sweep
  long max_evals = 2000;
  double time_limit = 300;
  std::int64_t seed = 1;
  int threads = 0;  // 0: hardware concurrency
  int multistart = 1;
  std::string local;  // empty: LN_SBPLX for AUGLAG, LN_BOBYQA for G_MLSL*
};
/// The optimiser and local algorithm left to their defaults, resolved for this problem.
TuneRequest resolved(TuneRequest a, const ProblemFile& pf, bool pareto);
/// "nlopt:AUGLAG (local LN_SBPLX)" where a local algorithm is used, else the optimiser.
std::string optimizer_text(const TuneRequest& a);
/// The tuner's settings for the problem file (its [campaign] is the population of
/// failure_probability_upper requirements); `progress` (may be empty) gets (evaluations,
/// best cost, seconds).
TuneSettings tune_settings(const TuneRequest& a, const ProblemFile& pf,
                           std::function<void(long, double, double)> progress);
/// The requirements in a tuned file's [meta] record.
std::string requirements_meta(const std::vector<RequirementCheck>& checks);
/// "a (value 1); b (value -)": the requirements not met, or empty.
std::string unmet_requirements(const std::vector<RequirementCheck>& checks);
/// The tuned problem file tune --out writes (the whole problem, [tune] and a [meta] record).
std::string tuned_problem_toml(const ProblemFile& pf, const TuneResult& r, const TuneRequest& a);
/// tune --json without the record: optimizer, seed, status, evaluations, costs, history.
nlohmann::json tune_json(const TuneResult& r, const TuneSpec& spec, const TuneRequest& a);
/// The exit status of tune: 0 when the result is usable (or every requirement holds).
inline bool tune_succeeded(const TuneResult& r) {
  return r.opt.usable() || (!r.requirements.empty() && unmet_requirements(r.requirements).empty());
}

/// The options of ftstune tolerance.
struct ToleranceRequest {
  double s_max = 0, psi_max = 0;
  int random_runs = 16;
  int initial_conditions = 4;
  bool strict_S = false;
  std::int64_t seed = 1;
  int threads = 0;
};
/// The measurement's settings; UsageError naming --psi-max / --s-max when out of range.
ToleranceSettings tolerance_settings(const ToleranceRequest& a);
/// tolerance --json without the record (of measure_tolerance_study: every (dt, T) in "per_dt").
nlohmann::json tolerance_json(const ToleranceResult& r, const ToleranceSettings& s);
/// The class named `name` of v, or null.
const ToleranceClass* find_class(const std::vector<ToleranceClass>& v, const std::string& name);

/// One case of ftstune gap: a scheme on one (dt, T) on the LGVI model and the CVODE plant.
struct GapRow {
  Scheme scheme = Scheme::discrete;
  TimeGrid grid;
  Problem pb;
  RunSummary lgvi, cvode;
  CvodeStats stats;
  TrajectoryDifference diff;
  double cvode_seconds = 0;
};
/// Every case of the problem's study for both schemes; `each` (may be empty) sees each case as
/// it is done; the result is gap --json's "runs"; `failures` counts CVODE solver failures.
nlohmann::json run_gap(const Problem& base, const std::function<void(const GapRow&)>& each, int& failures);

/// The options of ftstune falsify.
struct FalsifyRequest {
  std::string scheme = "discrete";
  std::string objective = "dV_max";
  std::string optimizer = "nlopt:GN_CRS2_LM";
  long budget = 400;
  std::int64_t seed = 1;
  std::vector<double> rotation_center;  // empty or 3 numbers
  double rotation_max = 3.14159265358979323846, omega_max = 1.0, position_max = 1.0, velocity_max = 0.5,
         torque_max = 0.0;
};
/// The search's settings; UsageError naming the option on a bad choice.
FalsifySettings falsify_settings(const FalsifyRequest& a);
/// The worst case as the problem file falsify --out writes (simulate replays it).
std::string worst_case_toml(const Problem& pb, const FalsifyResult& r, const FalsifyRequest& a);

/// The branch and bound of ftstune certify over pf's [certify] (present); UsageError on bad input.
certify::CertifyResult run_certify(const ProblemFile& pf, int threads);
/// The same on `executor`'s threads or MPI ranks (collective; every process gets the result);
/// `progress` (boxes evaluated, frontier, seconds) after every round, on the writer.
certify::CertifyResult run_certify(const ProblemFile& pf, exec::Executor& executor,
                                   std::function<void(long, long, double)> progress = {});
/// What a certificate says it is about, from the problem alone (function, condition, their
/// texts, v_min, coordinates, region, fixed values, parameters): certify --check compares a
/// certificate's fields with these. `R` from certify::describe_certification or a run.
nlohmann::json certificate_claims_json(const certify::CertifyResult& R);
/// certify --json without the record: every leaf, counterexamples, fractions, limits, samples.
nlohmann::json certificate_json(const ProblemFile& pf, const certify::CertifyResult& R, int threads);

}  // namespace ftstune

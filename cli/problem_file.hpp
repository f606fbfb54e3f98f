#pragma once
// A whole problem file as the command line reads it: the core's problem plus the sections
// of the layers above it ([tune], [report], [campaign]); [meta] is a free-form record. One loader, one
// TOML writer and one JSON record for all of them, produced from the sections' schemas.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "campaign/settings.hpp"
#include "src/problem.hpp"
#include "certify/certify_spec.hpp"
#include "src/schema.hpp"
#include "tuning/tune_spec.hpp"

namespace ftstune {

/// What `report` computes beyond the study ([report] in a problem file).
struct ReportSettings {
  std::string tune_optimizer = "nlopt:LN_SBPLX";  // tunes the problem's [tune], or the default discrete tuning
  long tune_max_evals = 2000;
  double tune_time_limit = 60;  // s
  double s_max = 0.1;           // N of (81) for the tolerance of eq (82)
  double psi_max = 0.5;
  long tolerance_random_runs = 8;
};
Section report_section(ReportSettings& r);

struct ProblemFile {
  Problem problem;
  std::optional<TuneSpec> tune;
  std::optional<ReportSettings> report;  // absent: the defaults (and not written)
  std::optional<campaign::CampaignSettings> campaign;  // what ftstune campaign samples
  std::optional<certify::CertifySpec> certify;  // [certify]: what `certify` proves
};

ProblemFile read_problem_file(const ProblemDocument& doc);
ProblemFile load_problem_file(const std::string& path, const std::vector<std::string>& overrides = {});

/// Every section of a problem file bound to pf (the optional ones when present), in file order.
std::vector<Section> problem_file_sections(ProblemFile& pf);
/// The whole file as TOML; `header` lines become comments at the top.
std::string problem_file_toml(const ProblemFile& pf, const std::vector<std::string>& header = {});
/// Every section of the file as JSON, as in the file ({"plant": {...}, ...}).
nlohmann::json problem_file_json(const ProblemFile& pf);
/// The record of a problem in outputs: {"source", and every section as in the file}.
nlohmann::json problem_json(const Problem& pb, const TuneSpec* tune = nullptr);
/// The README's key table: every section any problem file may hold.
std::string all_keys_markdown();

}  // namespace ftstune

#pragma once
// Machine-readable output of the command line: trajectory CSV, JSON summaries, the record
// of the problem and the versions that produced a result, atomic file writes.

#include <nlohmann/json.hpp>
#include <string>

#include "src/cvode_plant.hpp"
#include "src/problem.hpp"
#include "src/run_summary.hpp"
#include "src/step_record.hpp"
#include "tuning/tune_spec.hpp"

namespace ftstune {

/// The trajectory as CSV text (header + one row per step, 17 significant digits).
std::string trajectory_csv(const RolloutWorkspace<double>& ws, long rows);

nlohmann::json versions_json();
/// {"problem": the problem's record, "versions": ...}: what every JSON output carries.
nlohmann::json record_json(const Problem& pb, const TuneSpec* tune = nullptr);
/// The problem's plausibility warnings (src/plausibility.hpp): [{"key", "message"}, ...].
nlohmann::json warnings_json(const Problem& pb);
/// "ok", or "diverged@17": a rollout's status and failure step for a table cell.
std::string status_cell(const RolloutResult& r);
/// The run's figures (the `runs` entries of reproduce and the summary of simulate).
nlohmann::json run_json(const RunSummary& s);
/// The CVODE integration's settings and counters.
nlohmann::json cvode_stats_json(const CvodeStats& st, const CvodeSettings& cv, CvodeMode mode);

/// Writes text atomically (temporary file, then rename), creating parent folders; throws on failure.
void write_text(const std::string& path, const std::string& text);
/// j plus the record of the problem and versions, as the text of a JSON file.
std::string json_text(nlohmann::json j, const Problem& pb, const TuneSpec* tune = nullptr);

}  // namespace ftstune

#pragma once
// Machine-readable output of the command line: trajectory CSV, JSON summaries,
// the problem and the versions that produced a result.

#include <nlohmann/json.hpp>
#include <string>

#include "increments.hpp"
#include "problem.hpp"
#include "rollout.hpp"

namespace ftstune {

/// The trajectory as CSV text (header + one row per step, 17 significant digits).
std::string trajectory_csv(const RolloutWorkspace<double>& ws, long rows);

nlohmann::json problem_json(const Problem& pb);
nlohmann::json versions_json();
/// The run's figures (the `runs` entries of reproduce and the summary of simulate).
nlohmann::json run_json(const RunSummary& s);

/// Writes text atomically (temporary file, then rename); throws on failure.
void write_text(const std::string& path, const std::string& text);

}  // namespace ftstune

#pragma once
// Problem files (TOML): the core's sections described once (problem_sections), loaded,
// validated, overridden with --set and written back. Every error is a ProblemError naming
// the file, the key and the rule. Sections of higher layers ([tune], [report], ...) are
// read from the same ProblemDocument by their own descriptions.

#include <string>
#include <vector>

#include "src/problem.hpp"
#include "src/schema.hpp"

namespace ftstune {

/// The core's sections, bound to pb, in file order: plant, scenario, trajectory, options,
/// discrete, continuous, disturbance (force, torque), cvode.
std::vector<Section> problem_sections(Problem& pb);

/// Top-level sections that higher layers read from the same file (the core accepts them).
const std::vector<std::string>& extension_sections();

/// Reads the core's sections; the file may hold only those and extension_sections().
Problem read_problem(const ProblemDocument& doc);

/// Loads and validates a problem file; `overrides` are "section.key=value" strings
/// applied to the file's contents before validation (same rules as the file).
Problem load_problem(const std::string& path, const std::vector<std::string>& overrides = {});

/// Parses and validates problem text (`name` is used in error messages).
Problem parse_problem(const std::string& text, const std::string& name,
                      const std::vector<std::string>& overrides = {});

/// The core's sections as TOML that load_problem reads back to the same values (17
/// significant digits). `header` lines are written first as comments.
std::string problem_to_toml(const Problem& pb, const std::vector<std::string>& header = {});


}  // namespace ftstune

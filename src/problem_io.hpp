#pragma once
// Problem files (TOML): load, validate, override with --set, write back.
// Every error is a ProblemError naming the file, the key and the rule.

#include <string>
#include <vector>

#include "problem.hpp"

namespace ftstune {

/// Loads and validates a problem file; `overrides` are "section.key=value" strings
/// applied to the file's contents before validation (same rules as the file).
Problem load_problem(const std::string& path, const std::vector<std::string>& overrides = {});

/// Parses and validates problem text (`name` is used in error messages).
Problem parse_problem(const std::string& text, const std::string& name,
                      const std::vector<std::string>& overrides = {});

/// The problem as a complete TOML document that load_problem reads back to the same
/// values (17 significant digits). `header` lines are written first as comments.
std::string problem_to_toml(const Problem& pb, const std::vector<std::string>& header = {});

/// The problem's current value of a tunable parameter ("discrete.kl", ...; K_scale is 1),
/// or false for an unknown name: the one list of tunable names.
bool tune_parameter_value(const Problem& pb, const std::string& name, double& value);

/// Writes text to `path` atomically: a temporary file beside it, then a rename.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace ftstune

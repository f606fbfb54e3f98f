#pragma once
// Running a helper program (gnuplot) without a shell: an argument vector, a working
// directory set directly, stdout and stderr to a log file.

#include <string>
#include <vector>

namespace ftstune {

/// The absolute path of `name` on PATH, or "" when it is not there.
std::string find_program(const std::string& name);

/// Runs program (an absolute path) with argv in directory `dir`, stdout and stderr to
/// `log_path`; returns its exit status (0 ok), or −1 when it could not start, or 128 + n
/// when signal n killed it.
int run_program(const std::string& program, const std::vector<std::string>& argv, const std::string& dir,
                const std::string& log_path);

}  // namespace ftstune

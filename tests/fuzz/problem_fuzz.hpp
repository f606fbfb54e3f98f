#pragma once
// The problem loader under hostile input: fuzz_problem_input() feeds one input to the loader
// and --set, and checks that a file that loads writes back to text that loads to the same
// text. Anything but a ProblemError (a crash, another exception, a failed round trip)
// aborts, which libFuzzer (fuzz_problem) and the regression test (fuzz_regression) report.
//
// Input format: the problem file's text, optionally followed by a line "%%" and one
// --set assignment per line; or, when it starts with '{', a certificate (certify --check's
// input: its shapes checked, its problem_toml loaded).

#include <cstddef>
#include <cstdint>

namespace ftstune {
void fuzz_problem_input(const std::uint8_t* data, std::size_t size);
}

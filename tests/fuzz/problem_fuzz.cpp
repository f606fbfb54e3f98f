#include "tests/fuzz/problem_fuzz.hpp"

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "cli/certificate_file.hpp"
#include "cli/problem_file.hpp"

namespace ftstune {

namespace {
/// A certificate (certify --check's input): read with every shape checked; its problem_toml
/// through the problem loader. Only a ProblemError may come out.
void fuzz_certificate(const std::string& input) {
  try {
    const nlohmann::json j = parse_certificate_text(input, "fuzz.json");
    (void)read_certificate(j, "fuzz.json");
    if (j.contains("problem_toml") && j["problem_toml"].is_string())
      (void)read_problem_file(ProblemDocument::parse(j["problem_toml"].get<std::string>(), "fuzz.json (problem_toml)"));
  } catch (const ProblemError&) {
  }
}
}  // namespace

void fuzz_problem_input(const std::uint8_t* data, std::size_t size) {
  if (size > ProblemDocument::kMaxProblemFileBytes) return;  // the loader refuses these before parsing
  const std::string input(reinterpret_cast<const char*>(data), size);
  if (!input.empty() && input[0] == '{') return fuzz_certificate(input);  // no TOML file starts with '{' 
  std::string text = input;
  std::vector<std::string> sets;
  if (const size_t marker = input.find("\n%%\n"); marker != std::string::npos) {
    text = input.substr(0, marker);
    std::stringstream rest(input.substr(marker + 4));
    for (std::string line; std::getline(rest, line);) sets.push_back(line);
  }
  std::string written;
  try {
    const ProblemFile pf = read_problem_file(ProblemDocument::parse(text, "fuzz.toml", sets));
    written = problem_file_toml(pf);
  } catch (const ProblemError&) {
    return;  // refused with a message: what the loader must do with bad input
  }
  // a file that loads writes back to text that loads to the same text
  try {
    const ProblemFile back = read_problem_file(ProblemDocument::parse(written, "fuzz-roundtrip.toml"));
    if (const std::string again = problem_file_toml(back); again != written) {
      std::fprintf(stderr, "fuzz: the written problem does not read back to itself:\n%s\n-- read back and written again:\n%s\n",
                   written.c_str(), again.c_str());
      std::abort();
    }
  } catch (const ProblemError& e) {
    std::fprintf(stderr, "fuzz: the written problem does not load: %s\n%s\n", e.what(), written.c_str());
    std::abort();
  }
}

}  // namespace ftstune

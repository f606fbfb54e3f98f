// libFuzzer entry point (built with -DFTSTUNE_FUZZ=ON and clang): fuzz_problem CORPUS_DIR.
#include "tests/fuzz/problem_fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ftstune::fuzz_problem_input(data, size);
  return 0;
}

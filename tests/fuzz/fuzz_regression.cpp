// Every input kept in tests/fuzz/corpus (crashes found by the fuzzer, and hand-made hostile
// files) and every problems/*.toml through the fuzz harness: a test that fails (aborts)
// when the loader regresses on one of them.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>

#include "tests/fuzz/problem_fuzz.hpp"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  long n = 0;
  for (int i = 1; i < argc; ++i) {
    for (const auto& entry : fs::recursive_directory_iterator(argv[i])) {
      if (!entry.is_regular_file()) continue;
      std::ifstream in(entry.path(), std::ios::binary);
      const std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      ftstune::fuzz_problem_input(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
      ++n;
    }
  }
  std::cout << "fuzz regression: " << n << " inputs, none crashed\n";
  return n > 0 ? 0 : 1;
}

// libFuzzer entry point (built with -DFTSTUNE_FUZZ=ON and clang): fuzz_problem CORPUS_DIR.
// One mutation in four is structural: a run of '[' / '{' openers or of dotted key parts
// (nesting depth and key-path length, which byte mutations rarely grow) is inserted.
#include <cstring>
#include <random>

#include "tests/fuzz/problem_fuzz.hpp"

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ftstune::fuzz_problem_input(data, size);
  return 0;
}

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t max_size,
                                               unsigned int seed) {
  std::minstd_rand rng(seed);
  if (rng() % 4 != 0 || size == 0) return LLVMFuzzerMutate(data, size, max_size);
  static const char* pieces[] = {"[", "{a=", "a.", "[[", "\"a\":[", "{\"a\":"};
  const char* piece = pieces[rng() % (sizeof pieces / sizeof *pieces)];
  const std::size_t len = std::strlen(piece);
  std::size_t copies = 1 + rng() % 40000;
  if (size + copies * len > max_size) copies = (max_size - size) / len;
  if (copies == 0) return LLVMFuzzerMutate(data, size, max_size);
  const std::size_t at = rng() % (size + 1);
  std::memmove(data + at + copies * len, data + at, size - at);
  for (std::size_t i = 0; i < copies; ++i) std::memcpy(data + at + i * len, piece, len);
  return size + copies * len;
}

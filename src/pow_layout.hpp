#pragma once
// The layout of the tables of src/pow_core.hpp (src/pow_tables.hpp, made by
// scripts/gen_pow_tables.cpp from this header and src/pow_tables_gen.hpp).

#include <cstdint>

namespace ftstune::powcore {

inline constexpr int kLogN = 128;  // log table entries (7 bits of z)
inline constexpr int kExpN = 128;  // exp table entries (2^(j/128))
inline constexpr int kAtanN = 8;   // atan table: atan(k/8), k = 0..8
inline constexpr std::int64_t kOff = 0x3fe6955500000000LL;  // bits of the lower end of z's range

struct LogEntry {
  double invc, logc, logctail;  // 1/c, log c rounded to a multiple of 2^-43, the rest of log c
};

}  // namespace ftstune::powcore

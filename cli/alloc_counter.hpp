#pragma once
// Counts heap allocations made through global operator new (bench uses it to show the
// rollout loop allocates nothing).
#include <cstdint>

namespace ftstune {
std::uint64_t heap_allocations();
}

#!/usr/bin/env bash
# Configures and builds ftstune into build/ (RelWithDebInfo, warnings on). Extra
# arguments go to cmake's configure step.
# -g1 (line tables only): backtraces and profiles keep function, file and line, and the heavy
# files compile ~30 % faster than with -g (cli/results.cpp and cli/cmd_tune.cpp side by side:
# 22.4 -> 15.6 s); for a debugger's view of local variables configure with
# -DCMAKE_BUILD_TYPE=Debug or pass -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g -DNDEBUG".
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" "$@" >/dev/null
cmake --build build -j "$(nproc)"

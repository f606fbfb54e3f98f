# ftstune::batch: W rollouts in lock-step, one per SIMD lane, on the core's laws
# instantiated with a lane type (batch/lane.hpp, xsimd). Depends only on src/.
#
# One kernel per ISA, each its own shared library compiled with that ISA's flags; the
# dispatcher (batch_rollout.cpp, baseline flags) picks at run time the best one the CPU
# supports. No other code gets -m flags and there is no -march=native: every executable runs on
# any x86-64 (a CPU without AVX-512 gets the AVX2 or SSE2 kernel). Why shared libraries: a
# kernel instantiates the same inline Eigen/std functions as the baseline code; linked
# statically the linker would keep one copy, possibly the AVX-512 one. Each kernel has hidden
# visibility, exports one symbol (kernel.map) and binds its own symbols (-Bsymbolic).
set(FTSTUNE_SIMD_KERNELS "sse2;avx2;avx512" CACHE STRING "SIMD kernels to build (any of sse2, avx2, avx512)")
find_path(XSIMD_INCLUDE xsimd/xsimd.hpp)
if(NOT XSIMD_INCLUDE)
  message(FATAL_ERROR "ftstune: xsimd not found. Install the Debian package 'libxsimd-dev'.")
endif()

set(FTSTUNE_FLAGS_sse2 "")
set(FTSTUNE_FLAGS_avx2 -mavx2 -mfma)
# (-Wno-*uninitialized: GCC 12 false positives inside its own avx512fintrin.h)
set(FTSTUNE_FLAGS_avx512 -mavx512f -mavx512dq -mavx512bw -mavx512vl -mavx2 -mfma -Wno-uninitialized -Wno-maybe-uninitialized)
set(kernel_defs "")
foreach(isa IN LISTS FTSTUNE_SIMD_KERNELS)
  if(NOT isa MATCHES "^(sse2|avx2|avx512)$")
    message(FATAL_ERROR "FTSTUNE_SIMD_KERNELS: '${isa}' is not one of sse2, avx2, avx512")
  endif()
  string(TOUPPER ${isa} ISA)
  add_library(ftstune_batch_${isa} SHARED kernel.cpp)
  target_include_directories(ftstune_batch_${isa} PRIVATE ${PROJECT_SOURCE_DIR} ${XSIMD_INCLUDE})
  target_link_libraries(ftstune_batch_${isa} PRIVATE Eigen3::Eigen)
  # the baseline's static alignment, so that Eigen members of shared structs (Problem,
  # StepRecord<double>) have the same layout on both sides of the boundary
  target_compile_definitions(ftstune_batch_${isa} PRIVATE FTSTUNE_KERNEL_ISA_${ISA} EIGEN_MAX_STATIC_ALIGN_BYTES=16)
  # -O3 (FTSTUNE_HOT_LOOP_OPT) as rollout.cpp (the scalar loop): at -O2 GCC leaves xsimd's mask
  # operators and small Eigen loops over lanes out of line (measured: avx512 lanes 12.3k -> 17.0k
  # rollouts/s)
  target_compile_options(ftstune_batch_${isa} PRIVATE ${FTSTUNE_FLAGS_${isa}} ${FTSTUNE_HOT_LOOP_OPT})
  set_target_properties(ftstune_batch_${isa} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_link_options(ftstune_batch_${isa} PRIVATE
    -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/kernel.map -Wl,-Bsymbolic)
  list(APPEND kernel_defs FTSTUNE_HAVE_KERNEL_${ISA})
endforeach()

add_library(ftstune_batch STATIC batch_rollout.cpp engine.cpp)
add_library(ftstune::batch ALIAS ftstune_batch)
target_compile_definitions(ftstune_batch PRIVATE ${kernel_defs})
target_link_libraries(ftstune_batch PUBLIC ftstune::core)
foreach(isa IN LISTS FTSTUNE_SIMD_KERNELS)
  target_link_libraries(ftstune_batch PUBLIC ftstune_batch_${isa})
endforeach()

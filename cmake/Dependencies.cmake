# Every dependency of ftstune, in one place. All come from Debian 12 packages;
# scripts/install-deps.sh installs exactly this list.
#
#   Eigen 3.4      libeigen3-dev        core (fixed-size linear algebra)
#   Ceres 2.1      libceres-dev         tests (Jet through the SO(3) maps); tuning
#   NLopt 2.7      libnlopt-cxx-dev     tuning, falsification
#   SUNDIALS 6.4   libsundials-dev      continuous-time reference (CVODE)
#   Catch2 2.13    catch2               tests
#   CLI11          libcli11-dev         command line
#   toml++ 3       libtomlplusplus-dev  problem files
#   nlohmann-json  nlohmann-json3-dev   machine-readable output
#   Boost 1.74     libboost-dev         campaigns: Clopper–Pearson bounds (Boost.Math beta quantiles, headers only)
#   Open MPI 4.1   libopenmpi-dev       campaigns across ranks (optional: FTSTUNE_WITH_MPI is on when FindMPI
#                  openmpi-bin          finds it; mpirun runs the MPI tests)
#   MPFI 1.5, MPFR libmpfi-dev, libmpfr-dev  certify (rigorous interval elementary functions)
#   (gnuplot-nox, run-time only: figures; python3, test-time only: the CLI test)
#   pybind11 2.10  pybind11-dev, python3-dev, python3-numpy   the Python module (optional,
#                  cmake/Python.cmake; python3-pytest, python3-matplotlib: its tests)

macro(ftstune_find name debian_package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR
      "ftstune: dependency ${name} ${ARGN} not found. Install "
      "'${debian_package}' (apt-get install ${debian_package}), or run "
      "'sudo bash scripts/install-deps.sh' to install every dependency.")
  endif()
  message(STATUS "ftstune: found ${name} ${${name}_VERSION} (${debian_package})")
endmacro()

find_package(Threads REQUIRED)
ftstune_find(Eigen3 libeigen3-dev 3.4 NO_MODULE)
ftstune_find(Ceres libceres-dev 2.1)
ftstune_find(NLopt libnlopt-cxx-dev 2.7)
ftstune_find(SUNDIALS libsundials-dev 6.4)
ftstune_find(CLI11 libcli11-dev)
ftstune_find(tomlplusplus libtomlplusplus-dev 3)
ftstune_find(nlohmann_json nlohmann-json3-dev 3.11)
ftstune_find(Boost libboost-dev 1.74)
# MPI is optional: without it campaigns run on threads and shards only.
find_package(MPI COMPONENTS CXX QUIET)
include(CMakeDependentOption)
cmake_dependent_option(FTSTUNE_WITH_MPI "Build the MPI executor of campaigns (on when MPI is found)" ON
                       "MPI_CXX_FOUND" OFF)
if(FTSTUNE_WITH_MPI)
  message(STATUS "ftstune: found MPI ${MPI_CXX_VERSION} (libopenmpi-dev): campaigns run under mpirun")
else()
  message(STATUS "ftstune: MPI not found or FTSTUNE_WITH_MPI=OFF (install libopenmpi-dev for campaigns under mpirun)")
endif()
if(FTSTUNE_BUILD_TESTS)
  ftstune_find(Catch2 catch2 2.13)
endif()

# MPFI and MPFR (certify): no CMake config files in Debian, so by library and header.
foreach(lib mpfi mpfr gmp)
  string(TOUPPER ${lib} LIB)
  find_library(FTSTUNE_${LIB}_LIB ${lib})
  find_path(FTSTUNE_${LIB}_INCLUDE ${lib}.h)
  if(NOT FTSTUNE_${LIB}_LIB OR NOT FTSTUNE_${LIB}_INCLUDE)
    message(FATAL_ERROR "ftstune: dependency ${lib} not found. Install "
      "the Debian package libmpfi-dev (it brings libmpfr-dev and libgmp-dev), or run 'sudo bash scripts/install-deps.sh'.")
  endif()
endforeach()
message(STATUS "ftstune: found MPFI ${FTSTUNE_MPFI_LIB} (libmpfi-dev)")

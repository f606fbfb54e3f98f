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
#   (gnuplot-nox, run-time only: figures; python3, test-time only: the CLI test)
#   pybind11 2.10  pybind11-dev, python3-dev, python3-numpy   the Python module (optional,
#                  cmake/Python.cmake; python3-pytest, python3-matplotlib: its tests)

macro(ftstune_find name debian_package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR
      "ftstune: dependency ${name} ${ARGN} not found. Install the Debian package "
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
if(FTSTUNE_BUILD_TESTS)
  ftstune_find(Catch2 catch2 2.13)
endif()

# The Python module (python/): pybind11 over the same libraries the command line uses.
# On by default when pybind11 (pybind11-dev), the Python headers (python3-dev) and numpy
# (python3-numpy) are found for the system interpreter; cleanly off otherwise.
#
# The interpreter is Debian's /usr/bin/python3 when it exists (the one the Debian
# packages pybind11-dev, python3-numpy, python3-pytest, python3-matplotlib serve), not
# whichever python3 comes first on PATH (pyenv and venvs have no numpy); pass
# -DPython3_EXECUTABLE=... to choose another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the ftstune module")
endif()
set(_ftstune_python_ok OFF)
set(_ftstune_python_why "")
if(FTSTUNE_SANITIZE OR FTSTUNE_FUZZ)
  # a sanitized extension cannot be loaded by the (unsanitized) system interpreter
  set(_ftstune_python_why "not with FTSTUNE_SANITIZE / FTSTUNE_FUZZ")
else()
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
endif()
if(_ftstune_python_why)
elseif(NOT Python3_FOUND)
  set(_ftstune_python_why "no Python 3 interpreter with headers (python3-dev)")
else()
  find_package(pybind11 2.6 CONFIG QUIET)
  if(NOT pybind11_FOUND)
    set(_ftstune_python_why "pybind11 not found (pybind11-dev)")
  else()
    execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy; print(numpy.__version__)"
                    RESULT_VARIABLE _np_rc OUTPUT_VARIABLE _np_version ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT _np_rc EQUAL 0)
      set(_ftstune_python_why "numpy not importable by ${Python3_EXECUTABLE} (python3-numpy)")
    else()
      set(_ftstune_python_ok ON)
    endif()
  endif()
endif()
option(FTSTUNE_PYTHON "Build the Python module ftstune (pybind11 + numpy)" ${_ftstune_python_ok})
if(FTSTUNE_PYTHON AND NOT _ftstune_python_ok)
  message(FATAL_ERROR "ftstune: FTSTUNE_PYTHON=ON but ${_ftstune_python_why}; "
                      "sudo bash scripts/install-deps.sh installs it, or pass -DFTSTUNE_PYTHON=OFF")
endif()
if(FTSTUNE_PYTHON)
  message(STATUS "ftstune: Python module for ${Python3_EXECUTABLE} ${Python3_VERSION}, pybind11 ${pybind11_VERSION}, numpy ${_np_version}")
  # The static libraries go into a shared module.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
else()
  message(STATUS "ftstune: Python module off (${_ftstune_python_why})")
endif()

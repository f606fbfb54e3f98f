# ftstune::ftstune: the controller as a library, for a simulator or flight stack of one's own.
# Public headers only (include/ftstune/controller.hpp, the C ABI include/ftstune/controller.h);
# the implementation runs the closed loop's own law evaluation (src/closed_loop.hpp) and reads
# problem files with the command line's loader (cli/problem_file.hpp).
#   ftstune_embed:  static, for the Python module and the tests (the same objects)
#   ftstune_shared: libftstune.so, what `cmake --install` installs and ftstune::ftstune names
add_library(ftstune_embed STATIC controller.cpp c_api.cpp)
target_include_directories(ftstune_embed PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(ftstune_embed PUBLIC ftstune::app)

add_library(ftstune_shared SHARED controller.cpp c_api.cpp)
add_library(ftstune::ftstune ALIAS ftstune_shared)
set_target_properties(ftstune_shared PROPERTIES OUTPUT_NAME ftstune VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME ftstune
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_include_directories(ftstune_shared PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ftstune_shared PRIVATE ftstune::app)
# only the public API is exported (libftstune.map); --as-needed: no DT_NEEDED for what the
# controller never calls (Ceres, the SIMD kernels)
target_link_options(ftstune_shared PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/libftstune.map
                    -Wl,--as-needed -Wl,--no-undefined)

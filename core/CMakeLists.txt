# The version and commit (core/version.h) come from a source written at every build by
# cmake/version.cmake, replaced only when the commit changes.
set(version_cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_custom_target(cylpose_version_source
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${version_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${version_cpp}
  COMMENT "" VERBATIM)
cylpose_library(core SOURCES error.cpp camera.cpp joint_estimate.cpp dataset_paths.cpp files.cpp
                             internal/png.cpp internal/lzf.cpp ${version_cpp}
  PUBLIC Eigen3::Eigen
  PRIVATE ZLIB::ZLIB)
add_dependencies(cylpose_core cylpose_version_source)

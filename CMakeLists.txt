cmake_minimum_required(VERSION 3.22)
# C is enabled because PCL's VTK config needs it.
project(cylpose VERSION 0.1.0 DESCRIPTION "Posture measurement benchmark for articulated manipulators"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# The libraries are static; the Python module (python/) links them into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CYLPOSE_WERROR "Fail the build on a warning in cylpose's own code" ON)
option(CYLPOSE_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CYLPOSE_FUZZ "Build the libFuzzer targets in fuzz/ (clang; everything instrumented)" OFF)

if(CYLPOSE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CYLPOSE_FUZZ needs clang (the fuzz preset sets it)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)  # as for CYLPOSE_SANITIZE, below
endif()

if(CYLPOSE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen stops trusting malloc's 16-byte alignment and switches to its own aligned
  # allocator, which is not compatible with the one PCL's (uninstrumented) libraries use: a
  # cloud resized inside libpcl and freed in our code then looks like a heap overflow. Keep the
  # release builds' choice.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Warnings for our own targets only: third-party headers come in through imported targets,
# whose include directories CMake marks SYSTEM, so their warnings stay silent.
add_library(cylpose_warnings INTERFACE)
target_compile_options(cylpose_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${CYLPOSE_WERROR}>:-Werror>)
# GCC 12 under C++20 at -O3 warns that std::string's operator+ (a literal + a string) may
# overlap its own buffer: a false positive in libstdc++'s inlined code (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(cylpose_warnings INTERFACE -Wno-restrict)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io search kdtree features filters sample_consensus segmentation)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc)  # imgcodecs: the tests' reference
find_package(ZLIB REQUIRED)  # the PNG writer's checksums (core/internal/png.cpp)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)

include(GNUInstallDirs)
set(CYLPOSE_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/cylpose)

# Every folder is one library; includes are spelled from the repository root: "robots/urdf.h".
# Installed (cmake --install) as cylpose::<name> with the folder's public headers (not internal/)
# under include/cylpose/<folder>/.
function(cylpose_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(cylpose_${name} ${ARG_SOURCES})
  add_library(cylpose::${name} ALIAS cylpose_${name})
  set_target_properties(cylpose_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(cylpose_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                    $<INSTALL_INTERFACE:${CYLPOSE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(cylpose_${name} PUBLIC ${ARG_PUBLIC}
                        PRIVATE $<BUILD_INTERFACE:cylpose_warnings> ${ARG_PRIVATE})
  install(TARGETS cylpose_${name} EXPORT cylposeTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CYLPOSE_INSTALL_INCLUDEDIR}/${name}
          FILES_MATCHING PATTERN "*.h" PATTERN "internal" EXCLUDE)
endfunction()

add_subdirectory(core)
add_subdirectory(robots)
add_subdirectory(simulator)
add_subdirectory(estimator)
add_subdirectory(reports)
add_subdirectory(scenarios)
add_subdirectory(harness)
add_subdirectory(cli)

# Not under the sanitizers: an instrumented extension cannot load into an uninstrumented python3.
if(CYLPOSE_SANITIZE OR CYLPOSE_FUZZ)
  set(python_default OFF)
else()
  set(python_default ON)
endif()
option(CYLPOSE_PYTHON "Build the Python module in python/ (pybind11, numpy)" ${python_default})
if(CYLPOSE_PYTHON)
  add_subdirectory(python)
endif()

# The CMake package: find_package(cylpose) with CMAKE_PREFIX_PATH=<prefix> gives cylpose::core ..
# cylpose::harness (cmake/cylposeConfig.cmake.in finds their dependencies).
include(CMakePackageConfigHelpers)
set(CYLPOSE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/cylpose)
install(EXPORT cylposeTargets NAMESPACE cylpose:: DESTINATION ${CYLPOSE_CMAKE_DIR})
configure_package_config_file(cmake/cylposeConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/cylposeConfig.cmake
                              INSTALL_DESTINATION ${CYLPOSE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cylposeConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cylposeConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/cylposeConfigVersion.cmake
        DESTINATION ${CYLPOSE_CMAKE_DIR})
# The shipped robots and scenarios, for the examples and for scenarios that name them.
install(DIRECTORY robots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/cylpose/robots
        FILES_MATCHING PATTERN "*.urdf" PATTERN "*.stl" PATTERN "*.dae" PATTERN "*.obj"
                       PATTERN "*.yaml" PATTERN "*.md")
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/cylpose/scenarios
        FILES_MATCHING PATTERN "*.yaml")

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

if(CYLPOSE_FUZZ)
  add_subdirectory(fuzz)
endif()

option(CYLPOSE_BENCH "Build the Google Benchmark suites in bench/" ON)
if(CYLPOSE_BENCH)
  add_subdirectory(bench)
endif()

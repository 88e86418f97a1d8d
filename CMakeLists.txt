cmake_minimum_required(VERSION 3.22)
# C is enabled because PCL's VTK config needs it.
project(cylpose VERSION 0.1.0 DESCRIPTION "Posture measurement benchmark for articulated manipulators"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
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
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)

# Every folder is one library; includes are spelled from the repository root: "robots/urdf.h".
function(cylpose_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(cylpose_${name} ${ARG_SOURCES})
  add_library(cylpose::${name} ALIAS cylpose_${name})
  target_include_directories(cylpose_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(cylpose_${name} PUBLIC ${ARG_PUBLIC} PRIVATE cylpose_warnings ${ARG_PRIVATE})
endfunction()

add_subdirectory(core)
add_subdirectory(robots)
add_subdirectory(simulator)
add_subdirectory(estimator)
add_subdirectory(reports)
add_subdirectory(scenarios)
add_subdirectory(harness)
add_subdirectory(cli)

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

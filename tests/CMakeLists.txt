find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per library folder, mirroring the tree: tests/<folder>/*_test.cpp.
function(cylpose_test_folder folder)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_executable(${folder}_test ${sources})
  target_link_libraries(${folder}_test PRIVATE ${ARG_LIBS} cylpose_warnings GTest::gtest_main)
  target_compile_definitions(${folder}_test PRIVATE CYLPOSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # PRE_TEST: listing the tests happens when ctest runs, not at build time.
  gtest_discover_tests(${folder}_test DISCOVERY_MODE PRE_TEST)
endfunction()

cylpose_test_folder(core LIBS cylpose::core)
# OpenCV's PNG codec and zlib's adler32: the references for core/internal/png.h.
target_include_directories(core_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(core_test PRIVATE opencv_core opencv_imgproc opencv_imgcodecs ZLIB::ZLIB)
# PCL's LZF: the reference for core/internal/lzf.h.
target_include_directories(core_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(core_test PRIVATE ${PCL_IO_LIBRARIES})
cylpose_test_folder(robots LIBS cylpose::robots)
cylpose_test_folder(simulator LIBS cylpose::simulator)
target_include_directories(simulator_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(simulator_test PRIVATE ${PCL_LIBRARIES} opencv_core opencv_imgcodecs)
cylpose_test_folder(estimator LIBS cylpose::estimator cylpose::simulator)
# PCL's PCD reader and writers: the references for estimator/internal/pcd.h.
# and PCL's classes the stage tests use directly (the module holds the estimator's own).
target_link_libraries(estimator_test PRIVATE ${PCL_IO_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
                      ${PCL_FEATURES_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES})
cylpose_test_folder(scenarios LIBS cylpose::scenarios)
cylpose_test_folder(reports LIBS cylpose::reports nlohmann_json::nlohmann_json)
cylpose_test_folder(harness LIBS cylpose::harness nlohmann_json::nlohmann_json)
cylpose_test_folder(cli LIBS cylpose::estimator cylpose::simulator cylpose::reports
                    nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE CYLPOSE_BINARY="$<TARGET_FILE:cylpose>")
add_dependencies(cli_test cylpose)

# The harness end to end: the smoke scenario's gates must pass (exit 1 fails this test).
add_test(NAME smoke_evaluate
         COMMAND cylpose evaluate ${PROJECT_SOURCE_DIR}/scenarios/smoke.yaml
                 --out ${CMAKE_BINARY_DIR}/smoke_evaluate)
# The same on the detailed UR5's meshes.
add_test(NAME smoke_evaluate_detailed
         COMMAND cylpose evaluate ${PROJECT_SOURCE_DIR}/scenarios/smoke_detailed.yaml
                 --out ${CMAKE_BINARY_DIR}/smoke_evaluate_detailed)

# The inputs fuzzing found crashes with (tests/fuzz_regressions/<target>/) and the seed files,
# replayed through the fuzz targets' own code in every build.
foreach(target scenario urdf mesh dataset)
  add_executable(fuzz_${target}_replay ${PROJECT_SOURCE_DIR}/fuzz/fuzz_${target}.cpp
                 support/fuzz_replay.cpp)
  target_link_libraries(fuzz_${target}_replay PRIVATE cylpose_warnings)
endforeach()
target_link_libraries(fuzz_scenario_replay PRIVATE cylpose::scenarios)
target_link_libraries(fuzz_urdf_replay PRIVATE cylpose::robots)
target_link_libraries(fuzz_mesh_replay PRIVATE cylpose::robots)
target_link_libraries(fuzz_dataset_replay PRIVATE cylpose::estimator cylpose::reports)
add_test(NAME fuzz_scenario_regressions
         COMMAND fuzz_scenario_replay ${PROJECT_SOURCE_DIR}/tests/fuzz_regressions/fuzz_scenario
                 ${PROJECT_SOURCE_DIR}/scenarios)
add_test(NAME fuzz_urdf_regressions
         COMMAND fuzz_urdf_replay ${PROJECT_SOURCE_DIR}/tests/fuzz_regressions/fuzz_urdf
                 ${PROJECT_SOURCE_DIR}/robots/ur5)
add_test(NAME fuzz_mesh_regressions
         COMMAND fuzz_mesh_replay ${PROJECT_SOURCE_DIR}/tests/fuzz_regressions/fuzz_mesh
                 ${PROJECT_SOURCE_DIR}/fuzz/seeds/mesh)
add_test(NAME fuzz_dataset_regressions
         COMMAND fuzz_dataset_replay ${PROJECT_SOURCE_DIR}/tests/fuzz_regressions/fuzz_dataset
                 ${PROJECT_SOURCE_DIR}/fuzz/seeds/dataset)

# The CMake package: install into a fresh prefix, build and run examples/own_estimator against it
# (with the Python module's build: the installed package holds it; the sanitizer builds have
# neither, and their libraries would need the sanitizers' link flags downstream).
if(CYLPOSE_PYTHON)
  add_test(NAME install_and_build_example
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK=${CMAKE_BINARY_DIR}/install_example
                   -DPYTHON=${CYLPOSE_PYTHON_EXECUTABLE}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install_example.cmake)
endif()

# The Python module (python/): unittest, with the module from this build.
if(CYLPOSE_PYTHON)
  add_test(NAME python_module
           COMMAND ${CYLPOSE_PYTHON_EXECUTABLE} -m unittest discover -s
                   ${CMAKE_CURRENT_SOURCE_DIR}/python -p "test_*.py" -v)
  set_tests_properties(python_module PROPERTIES ENVIRONMENT
                       "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CYLPOSE_SOURCE_DIR=${PROJECT_SOURCE_DIR};CYLPOSE_BINARY=$<TARGET_FILE:cylpose>")
  # The README's Python example, as written, with the python3 a user's PATH gives.
  add_test(NAME python_readme_example
           COMMAND /usr/bin/env python3 ${PROJECT_SOURCE_DIR}/examples/python/score_my_estimator.py
                   ${CMAKE_BINARY_DIR}/python_readme_example)
  set_tests_properties(python_readme_example PROPERTIES ENVIRONMENT
                       "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
endif()

# The relative speed gate on the smoke frames (scenarios/smoke_speed.yaml): exit 1 fails it. Not
# under the sanitizers: they slow our code several times and PCL's (uninstrumented) not at all,
# so the ratio measures the instrumentation (2.3x under ASan against 16.9x in Release).
if(NOT CYLPOSE_SANITIZE)
  add_test(NAME smoke_speed_gate
           COMMAND cylpose evaluate ${PROJECT_SOURCE_DIR}/scenarios/smoke_speed.yaml
                   --out ${CMAKE_BINARY_DIR}/smoke_speed_gate
                   --junit ${CMAKE_BINARY_DIR}/smoke_speed_gate/junit.xml)
endif()

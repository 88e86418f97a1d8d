find_package(benchmark REQUIRED)
add_executable(cylpose_bench simulator_bench.cpp estimator_bench.cpp)
target_link_libraries(cylpose_bench PRIVATE cylpose::simulator cylpose::estimator benchmark::benchmark cylpose_warnings)
set_target_properties(cylpose_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

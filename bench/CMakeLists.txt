find_package(benchmark REQUIRED)
add_executable(cylpose_bench simulator_bench.cpp estimator_bench.cpp dataset_writer_bench.cpp
                             roofline_bench.cpp)
target_link_libraries(cylpose_bench PRIVATE cylpose::simulator cylpose::estimator benchmark::benchmark cylpose_warnings)
set_target_properties(cylpose_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# dataset_writer_bench.cpp times the simulator's internal PCD writer against PCL's and OpenCV's
# PNG settings.
target_include_directories(cylpose_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(cylpose_bench PRIVATE ${PCL_LIBRARIES} opencv_core opencv_imgcodecs)

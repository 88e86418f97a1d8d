find_package(CLI11 REQUIRED)
add_executable(cylpose main.cpp)
target_link_libraries(cylpose PRIVATE cylpose::reports cylpose::scenarios cylpose::estimator cylpose::simulator CLI11::CLI11
                      cylpose_warnings)
# The contract: build/cylpose.
set_target_properties(cylpose PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

find_package(CLI11 REQUIRED)
add_executable(cylpose main.cpp interrupt.cpp)
target_link_libraries(cylpose PRIVATE cylpose::reports cylpose::scenarios cylpose::estimator cylpose::simulator CLI11::CLI11 nlohmann_json::nlohmann_json
                      cylpose_warnings)
# The contract: build/cylpose.
set_target_properties(cylpose PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# `cylpose reproduce` reads the shipped scenario and writes the committed report in this tree.
target_compile_definitions(cylpose PRIVATE CYLPOSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

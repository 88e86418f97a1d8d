find_package(CLI11 REQUIRED)
add_executable(cylpose main.cpp)
install(TARGETS cylpose RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
target_link_libraries(cylpose PRIVATE cylpose::harness CLI11::CLI11 cylpose_warnings)
# The contract: build/cylpose.
set_target_properties(cylpose PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# `cylpose reproduce` reads the shipped scenario and writes the committed report in this tree.
target_compile_definitions(cylpose PRIVATE CYLPOSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

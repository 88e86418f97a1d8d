# A downstream project: its own posture estimator evaluated by cylpose's harness, built against an
# installed cylpose (cmake --install <cylpose build> --prefix P; then configure this with
# -DCMAKE_PREFIX_PATH=P).
cmake_minimum_required(VERSION 3.22)
project(own_estimator LANGUAGES C CXX)  # C: PCL's VTK config, found through cylpose's
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(cylpose 0.1 REQUIRED)
add_executable(own_estimator main.cpp)
target_link_libraries(own_estimator PRIVATE cylpose::harness)

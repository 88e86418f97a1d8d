cylpose_library(robots
  SOURCES robot_description.cpp urdf.cpp kinematic_model.cpp mesh.cpp signed_distance.cpp
          distance_field.cpp
  PUBLIC cylpose::core
  PRIVATE urdfdom::urdfdom_model assimp::assimp)
# Where the shipped robot descriptions live, for tools and tests that default to them.
target_compile_definitions(cylpose_robots PRIVATE
  CYLPOSE_ROBOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

cylpose_library(core SOURCES error.cpp camera.cpp joint_estimate.cpp dataset_paths.cpp files.cpp
  PUBLIC Eigen3::Eigen)

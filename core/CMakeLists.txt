cylpose_library(core SOURCES error.cpp camera.cpp joint_estimate.cpp PUBLIC Eigen3::Eigen)

cylpose_library(core SOURCES error.cpp camera.cpp PUBLIC Eigen3::Eigen)

cylpose_library(core SOURCES error.cpp PUBLIC Eigen3::Eigen)

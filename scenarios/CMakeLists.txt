cylpose_library(scenarios
  SOURCES scenario.cpp
  PUBLIC cylpose::core cylpose::robots cylpose::simulator
  PRIVATE cylpose::estimator yaml-cpp)

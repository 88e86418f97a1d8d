cylpose_library(scenarios
  SOURCES scenario.cpp
  PUBLIC cylpose::core cylpose::robots cylpose::simulator cylpose::reports
  PRIVATE cylpose::estimator yaml-cpp)

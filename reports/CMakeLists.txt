cylpose_library(reports
  SOURCES scoring.cpp summary.cpp csv.cpp
  PUBLIC cylpose::core cylpose::scenarios
  PRIVATE nlohmann_json::nlohmann_json)

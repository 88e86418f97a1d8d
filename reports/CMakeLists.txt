cylpose_library(reports
  SOURCES scoring.cpp summary.cpp csv.cpp plots.cpp overlay.cpp evaluation.cpp journal.cpp
  PUBLIC cylpose::core cylpose::scenarios
  PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs opencv_imgproc)
target_include_directories(cylpose_reports SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

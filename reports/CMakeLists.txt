# Scoring, gates and the writers: core only (no scenario, simulator or estimator), so that a
# recording's estimates can be scored without the simulator's libraries.
cylpose_library(reports
  SOURCES scoring.cpp summary.cpp gates.cpp shard.cpp csv.cpp summary_json.cpp bootstrap.cpp
          report_markdown.cpp plots.cpp overlay.cpp evaluation.cpp run_identity.cpp by_occlusion.cpp
          junit.cpp bench_compare.cpp
  PUBLIC cylpose::core
  PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc)
target_include_directories(cylpose_reports SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

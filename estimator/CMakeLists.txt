cylpose_library(estimator
  SOURCES estimator.cpp model_fit.cpp dataset.cpp calibrate.cpp
          internal/model_fit_geometry.cpp internal/model_fit_correspondence.cpp
          internal/model_fit_problem.cpp internal/model_fit_cameras.cpp internal/wrist_search.cpp internal/model_fit_verdict.cpp
          internal/pcl_stages.cpp internal/fast_stages.cpp internal/cylinder_ransac.cpp internal/arm_geometry.cpp
          internal/wall_fit.cpp internal/camera_fit.cpp rig_tracker.cpp
          internal/pcd.cpp
  PUBLIC cylpose::core
  PRIVATE cylpose::robots ${PCL_LIBRARIES} nlohmann_json::nlohmann_json)
# PCL's headers for the sources and for the stage tests that include estimator/internal/pcl_stages.h.
target_include_directories(cylpose_estimator SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})

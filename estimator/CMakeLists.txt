cylpose_library(estimator
  SOURCES estimator.cpp stages.cpp fast.cpp dataset.cpp pcd.cpp model_fit.cpp
  PUBLIC cylpose::core
  PRIVATE cylpose::robots ${PCL_LIBRARIES} nlohmann_json::nlohmann_json)
# PCL's headers for the sources and for the stage tests that include estimator/stages.h.
target_include_directories(cylpose_estimator SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})

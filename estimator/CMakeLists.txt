cylpose_library(estimator
  SOURCES estimator.cpp model_fit.cpp dataset.cpp calibrate.cpp
          internal/model_fit_geometry.cpp internal/model_fit_correspondence.cpp
          internal/model_fit_problem.cpp internal/model_fit_blocks.cpp internal/model_fit_cameras.cpp internal/wrist_search.cpp internal/model_fit_verdict.cpp
          internal/pcl_stages.cpp internal/fast_stages.cpp internal/cylinder_ransac.cpp internal/arm_geometry.cpp
          internal/wall_fit.cpp internal/camera_fit.cpp rig_tracker.cpp
          internal/pcd.cpp
  PUBLIC cylpose::core
  # The PCL components pcl_reference's stages use, not ${PCL_LIBRARIES}: that list also holds
  # pcl_io and VTK, which no cylpose library calls (core/internal/lzf.h) and whose 55 shared
  # libraries cost every process about 36 ms to load.
  PRIVATE cylpose::robots ${PCL_COMMON_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
          ${PCL_FEATURES_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES}
          ${PCL_SEGMENTATION_LIBRARIES} nlohmann_json::nlohmann_json)
# PCL's headers for the sources and for the stage tests that include estimator/internal/pcl_stages.h.
target_include_directories(cylpose_estimator SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
# Without errno the library's sqrt is one instruction, inline and, on four lanes, one vector
# instruction: the same correctly rounded root, and nothing in the library reads errno. (With it,
# the wall fit's pass took each lane's root in a scalar register through the stack.)
target_compile_options(cylpose_estimator PRIVATE -fno-math-errno)
# The blocks' passes take the library's sqrt four lanes at a time. No contraction into
# FMA, so that every clone of the passes gives the baseline's bits (an x86-64-v4 clone would
# contract otherwise; without FMA it was no faster than the AVX2 one, and is not built). Their
# file-local helpers return four-lane vectors, whose ABI GCC warns about (-Wpsabi): none crosses
# the file.
set_source_files_properties(internal/model_fit_blocks.cpp PROPERTIES COMPILE_OPTIONS
                            "-ffp-contract=off;-Wno-psabi")

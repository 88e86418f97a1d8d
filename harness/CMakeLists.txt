# The runner: scenario -> simulator -> estimators -> error rows -> journal -> evaluation, and the
# dataset loops of render, estimate and score. Everything the command line runs lives here.
cylpose_library(harness
  SOURCES interrupt.cpp progress.cpp scenario_frames.cpp fingerprint.cpp journal.cpp render.cpp
          evaluate.cpp estimate.cpp calibrate.cpp occlusion_plan.cpp own_estimator.cpp
  PUBLIC cylpose::core cylpose::robots cylpose::simulator cylpose::estimator cylpose::scenarios
         cylpose::reports
  PRIVATE nlohmann_json::nlohmann_json)

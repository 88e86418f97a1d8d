cylpose_library(simulator
  SOURCES occluder.cpp occlusion_sampler.cpp scene.cpp sensor.cpp view_renderer.cpp rig.cpp simulator.cpp dataset_writer.cpp
          internal/pixel_kernels.cpp internal/frustum_grid.cpp internal/link_visibility.cpp
          internal/multipath.cpp internal/pcd_writer.cpp internal/lab_colour.cpp internal/paint_field.cpp
          internal/view_setup.cpp internal/occluder_hits.cpp internal/visual_mesh.cpp
  PUBLIC cylpose::core cylpose::robots
  PRIVATE embree TBB::tbb ${PCL_COMMON_LIBRARIES} nlohmann_json::nlohmann_json)
target_include_directories(cylpose_simulator SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# The renderer's per-pixel loops vectorize only when sqrt need not set errno and the compiler may
# evaluate both sides of a select; neither changes a result.
target_compile_options(cylpose_simulator PRIVATE -fno-math-errno -fno-trapping-math)

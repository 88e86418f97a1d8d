cylpose_library(estimator
  SOURCES estimator.cpp model_fit.cpp dataset.cpp calibrate.cpp
          internal/model_fit_geometry.cpp internal/model_fit_correspondence.cpp
          internal/model_fit_problem.cpp internal/model_fit_blocks.cpp internal/model_fit_cameras.cpp internal/wrist_search.cpp internal/model_fit_verdict.cpp
          internal/pcl_stages.cpp internal/fast_stages.cpp internal/cylinder_ransac.cpp internal/arm_geometry.cpp
          internal/wall_fit.cpp internal/camera_fit.cpp rig_tracker.cpp
          internal/pcd.cpp
  PUBLIC cylpose::core
  # No PCL library: pcl_reference's stages on PCL's compiled classes are the module below.
  PRIVATE cylpose::robots nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})

# pcl_reference's stages on PCL's compiled classes (internal/pcl_module.h), opened on their first
# call: linked into the libraries, PCL's features, filters, segmentation, search, kd-tree and
# sample-consensus libraries cost every cylpose process about 60 ms of relocation at start-up.
# The components it uses, not ${PCL_LIBRARIES}: that list also holds pcl_io and VTK, 55 shared
# libraries.
add_library(cylpose_pcl_stages MODULE internal/pcl_module.cpp)
target_include_directories(cylpose_pcl_stages PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(cylpose_pcl_stages SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(cylpose_pcl_stages PRIVATE Eigen3::Eigen cylpose_warnings
                      ${PCL_COMMON_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
                      ${PCL_FEATURES_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
                      ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES})
set_target_properties(cylpose_pcl_stages PROPERTIES CXX_VISIBILITY_PRESET hidden)
add_dependencies(cylpose_estimator cylpose_pcl_stages)
install(TARGETS cylpose_pcl_stages LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/cylpose)
# Where the loader looks (pcl_module::Candidates): from the installed bin/ and Python package
# to the installed module, the configured prefix's module, the build tree's.
file(RELATIVE_PATH pcl_from_bin /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR}/cylpose)
file(RELATIVE_PATH pcl_from_python /${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/cylpose
     /${CMAKE_INSTALL_LIBDIR}/cylpose)
set(pcl_module_paths
    "CYLPOSE_PCL_MODULE_NAME=\"$<TARGET_FILE_NAME:cylpose_pcl_stages>\""
    "CYLPOSE_PCL_MODULE_FROM_BIN=\"${pcl_from_bin}\""
    "CYLPOSE_PCL_MODULE_FROM_PYTHON=\"${pcl_from_python}\""
    "CYLPOSE_PCL_MODULE_INSTALLED=\"${CMAKE_INSTALL_FULL_LIBDIR}/cylpose/$<TARGET_FILE_NAME:cylpose_pcl_stages>\""
    "CYLPOSE_PCL_MODULE_BUILT=\"$<TARGET_FILE:cylpose_pcl_stages>\"")
set_source_files_properties(internal/pcl_stages.cpp PROPERTIES COMPILE_DEFINITIONS
                            "${pcl_module_paths}")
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

# ctest install_and_build_example: installs the build into a fresh prefix, checks that only
# public headers went in, builds examples/own_estimator against the installed package with
# find_package(cylpose), runs it on the smoke scenario, and imports the installed Python module.
#   cmake -DBUILD_DIR=.. -DSOURCE_DIR=.. -DWORK=.. -DPYTHON=.. -P install_example.cmake
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK})
set(prefix ${WORK}/prefix)
run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})

foreach(header core/observation.h harness/own_estimator.h harness/evaluate.h
               estimator/estimator.h reports/gates.h scenarios/scenario.h)
  if(NOT EXISTS ${prefix}/include/cylpose/${header})
    message(FATAL_ERROR "public header ${header} not installed")
  endif()
endforeach()
file(GLOB_RECURSE internal ${prefix}/include/cylpose/*/internal/*)
file(GLOB_RECURSE sources ${prefix}/include/cylpose/*.cpp)
if(internal OR sources)
  message(FATAL_ERROR "installed beyond the public headers: ${internal} ${sources}")
endif()
foreach(file bin/cylpose lib/cmake/cylpose/cylposeConfig.cmake
             lib/cmake/cylpose/cylposeTargets.cmake share/cylpose/robots/ur5/ur5.urdf)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "${file} not installed")
  endif()
endforeach()

# pcl_reference's module of PCL's stages, found from the installed binary (LD_DEBUG lists what
# the loader maps): the prefix's, not the build tree's.
file(GLOB module ${prefix}/lib*/cylpose/libcylpose_pcl_stages.so
     ${prefix}/lib*/*/cylpose/libcylpose_pcl_stages.so)
if(NOT module)
  message(FATAL_ERROR "libcylpose_pcl_stages.so not installed in ${prefix}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env LD_DEBUG=files ${prefix}/bin/cylpose evaluate
                        ${SOURCE_DIR}/scenarios/smoke.yaml --impl pcl_reference --frames 1
                        --methods proposed --out ${WORK}/pcl_reference
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE loader)
string(FIND "${loader}" "file=${module} [" at)
if(NOT rc EQUAL 0 OR at EQUAL -1)
  message(FATAL_ERROR "the installed cylpose did not run pcl_reference on ${module} (${rc})")
endif()

run("configuring the example" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/own_estimator
    -B ${WORK}/build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
run("building the example" ${CMAKE_COMMAND} --build ${WORK}/build)
run("running the example" ${WORK}/build/own_estimator ${SOURCE_DIR}/scenarios/smoke.yaml
    ${WORK}/out 4)
if(NOT EXISTS ${WORK}/out/summary.json OR NOT EXISTS ${WORK}/out/errors.csv)
  message(FATAL_ERROR "the example wrote no evaluation")
endif()
file(READ ${WORK}/out/summary.json summary)
string(JSON mae GET "${summary}" methods strict_filter all mae_deg)
message(STATUS "strict_filter q1-q3 MAE ${mae} deg")

run("importing the installed module" ${CMAKE_COMMAND} -E env
    PYTHONPATH=${prefix}/lib/python3/dist-packages ${PYTHON} -c
    "import cylpose; assert cylpose.__file__.startswith('${prefix}'), cylpose.__file__")
file(REMOVE_RECURSE ${WORK})

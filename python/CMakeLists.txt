# The Python module `cylpose` (pybind11 over the libraries and the harness; numpy arrays in and
# out): build/python/cylpose/ holds __init__.py and the extension _cylpose, importable with
# PYTHONPATH=build/python; `cmake --install` puts the package in
# <prefix>/lib/python3/dist-packages/cylpose.
#
# Debian's pybind11, python3-dev and python3-numpy serve Debian's interpreter: take it by default
# (a pyenv or conda python3 found first on PATH has no numpy of Debian's).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 REQUIRED CONFIG)
# Where the interpreter finds numpy: __init__.py adds it for another interpreter of the same
# Python version that has none (import cylpose works with any python3.11 on PATH).
execute_process(COMMAND ${Python3_EXECUTABLE} -c
                        "import numpy, os; print(os.path.dirname(os.path.dirname(numpy.__file__)))"
                OUTPUT_VARIABLE CYLPOSE_NUMPY_DIR OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE numpy_missing)
if(numpy_missing)
  message(FATAL_ERROR "numpy is missing for ${Python3_EXECUTABLE} (Debian: python3-numpy)")
endif()

set(package_dir ${CMAKE_BINARY_DIR}/python/cylpose)
# NO_EXTRAS: no link-time optimisation (minutes of linking on two cores for no measured gain).
pybind11_add_module(cylpose_python NO_EXTRAS module.cpp)
set_target_properties(cylpose_python PROPERTIES OUTPUT_NAME _cylpose
                      LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_link_libraries(cylpose_python PRIVATE cylpose::harness cylpose::estimator cylpose::reports
                      cylpose::simulator ${PCL_COMMON_LIBRARIES} cylpose_warnings)
target_include_directories(cylpose_python SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
configure_file(cylpose/__init__.py.in ${package_dir}/__init__.py @ONLY)

set(CYLPOSE_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
install(TARGETS cylpose_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/cylpose)
install(FILES ${package_dir}/__init__.py
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/cylpose)

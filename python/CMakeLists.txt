# The Python package `gamatr` (pybind11 extension _gamatr + pure-Python
# wrappers) into ${CMAKE_BINARY_DIR}/python/gamatr, so that
#   PYTHONPATH=build/python python3 -c "import gamatr"
# works after the build. Debian's interpreter is preferred (numpy and pytest
# come from python3-numpy and python3-pytest).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 REQUIRED CONFIG)

set(GAMATR_PY_DIR ${CMAKE_BINARY_DIR}/python/gamatr)
# NO_EXTRAS: no LTO (a serial link step) and no strip; symbols hidden below.
pybind11_add_module(_gamatr NO_EXTRAS gamatr_module.cc)
target_link_libraries(_gamatr PRIVATE gamatr_policy)
set_target_properties(_gamatr PROPERTIES CXX_VISIBILITY_PRESET hidden
                      LIBRARY_OUTPUT_DIRECTORY
                      ${GAMATR_PY_DIR})

set(GAMATR_PY_SOURCES __init__.py aec.py parallel.py policies.py spaces.py)
foreach(f ${GAMATR_PY_SOURCES})
  configure_file(gamatr/${f} ${GAMATR_PY_DIR}/${f} COPYONLY)
endforeach()

if(GAMATR_BUILD_TESTS)
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    LABELS python TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;GAMATR_BIN=${GAMATR_BIN_DIR};GAMATR_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

# The Python module kneectl (docs/python.md): pybind11 from Debian
# (pybind11-dev), Debian's /usr/bin/python3 with python3-dev and numpy.
# After a build it is importable from build/<preset>/python; cmake --install
# puts it in <prefix>/${KNEECTL_PYTHON_INSTALL_DIR}. Off in the asan preset: an
# extension built with ASan only loads into a python started with libasan
# preloaded.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "kneectl Python module: not built (needs python3-dev and pybind11-dev; -DKNEECTL_PYTHON=OFF silences this)")
  return()
endif()
set(KNEECTL_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
  "Where cmake --install puts the kneectl package, relative to the prefix (Debian's dist-packages)")

set(_kneectl_py_dir ${PROJECT_BINARY_DIR}/python/kneectl)
pybind11_add_module(kneectl_python MODULE kneectl_module.cpp)
set_target_properties(kneectl_python PROPERTIES OUTPUT_NAME _kneectl LIBRARY_OUTPUT_DIRECTORY ${_kneectl_py_dir})
target_link_libraries(kneectl_python PRIVATE kneectl::sweep kneectl_warnings)
if(TARGET kneectl_cvode)
  target_link_libraries(kneectl_python PRIVATE kneectl_cvode)
  target_compile_definitions(kneectl_python PRIVATE KNEECTL_HAVE_CVODE=1)
endif()
if(TARGET kneectl_fit)  # kneectl.fit (issue 21), where Ceres built knee_fit
  target_link_libraries(kneectl_python PRIVATE kneectl_fit)
  target_compile_definitions(kneectl_python PRIVATE KNEECTL_HAVE_FIT=1)
endif()
# The static libraries it links go into a shared object.
foreach(_lib IN ITEMS kneectl_sim kneectl_sweep kneectl_cvode kneectl_fit)
  if(TARGET ${_lib})
    set_target_properties(${_lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
endforeach()
add_custom_command(TARGET kneectl_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/kneectl/__init__.py ${_kneectl_py_dir}/__init__.py)
install(TARGETS kneectl_python LIBRARY DESTINATION ${KNEECTL_PYTHON_INSTALL_DIR}/kneectl COMPONENT runtime)
install(FILES kneectl/__init__.py DESTINATION ${KNEECTL_PYTHON_INSTALL_DIR}/kneectl COMPONENT runtime)
set(KNEECTL_PYTHON_MODULE_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)

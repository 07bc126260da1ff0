# The Python module `ugv` (docs/python.md): a package build/python/ugv holding the
# compiled extension _ugv (pybind11) beside __init__.py and its type stubs, for
# Debian's /usr/bin/python3. `PYTHONPATH=build/python` imports it from the tree.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter the module is built for")
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

# A shared object links the library's static archives: they must be position independent.
set_target_properties(ugv_core ugv_io ugv_client PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no link-time optimisation (minutes of linking for no measurable gain here).
pybind11_add_module(ugv_python NO_EXTRAS ${binding_sources})
set_target_properties(ugv_python PROPERTIES OUTPUT_NAME _ugv
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/ugv)
target_link_libraries(ugv_python PRIVATE ugv_core ugv_client ugv_warnings)

# The pure-Python part of the package (and its stubs) is copied beside the extension.
file(GLOB package_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ugv/*)
set(package_copies)
foreach(f IN LISTS package_files)
  get_filename_component(name ${f} NAME)
  set(copy ${CMAKE_BINARY_DIR}/python/ugv/${name})
  add_custom_command(OUTPUT ${copy} DEPENDS ${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${f} ${copy} COMMENT "Copying python/ugv/${name}")
  list(APPEND package_copies ${copy})
endforeach()
add_custom_target(ugv_python_files ALL DEPENDS ${package_copies})
add_dependencies(ugv_python ugv_python_files)

if(BUILD_TESTING)
  # The pytest suite (python/tests): the module from this tree, the CLI beside it.
  add_test(NAME Python.Pytest
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.Pytest PROPERTIES LABELS python TIMEOUT 300
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${CMAKE_BINARY_DIR}/python;UGV_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};UGV_SOURCE_DIR=${UGV_SOURCE_DIR}")
endif()

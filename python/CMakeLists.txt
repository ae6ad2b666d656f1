# The Python module `multirig` (design.md 10): pybind11 over the library, numpy arrays for pixels.
#
# Built into ${CMAKE_BINARY_DIR}/python/multirig/ (the C++ extension beside the package's
# __init__.py, stub and py.typed), so that `PYTHONPATH=build/python` imports it from the build
# tree; `cmake --install build --prefix P --component python` copies that folder to
# P/${MULTIRIG_PYTHON_INSTALL_DIR}.

# Debian's interpreter (its numpy and pytest are the ones the project names), not whatever python3
# comes first on PATH (a pyenv or conda one has neither, or another ABI).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(STATUS "multirig: Python module not built (needs python3-dev and pybind11-dev)")
    return()
endif()
message(STATUS "multirig: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION})")

set(MULTIRIG_PYTHON_PACKAGE ${CMAKE_BINARY_DIR}/python/multirig)
file(GLOB MULTIRIG_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: pybind11's own flags left out; the module's link-time optimisation is the
# project's (MULTIRIG_USE_LTO, the top CMakeLists.txt).
pybind11_add_module(multirig_python MODULE NO_EXTRAS ${MULTIRIG_PYTHON_SOURCES})
set_target_properties(multirig_python PROPERTIES
    OUTPUT_NAME _multirig
    LIBRARY_OUTPUT_DIRECTORY ${MULTIRIG_PYTHON_PACKAGE}
    INTERPROCEDURAL_OPTIMIZATION "${MULTIRIG_USE_LTO}")
target_link_libraries(multirig_python PRIVATE multirig multirig_warnings)

# The pure-Python part of the package, copied beside the extension (re-copied when edited).
set(MULTIRIG_PYTHON_FILES __init__.py __init__.pyi py.typed)
foreach(f ${MULTIRIG_PYTHON_FILES})
    configure_file(multirig/${f} ${MULTIRIG_PYTHON_PACKAGE}/${f} COPYONLY)
endforeach()

set(MULTIRIG_PYTHON_INSTALL_DIR
    lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages
    CACHE STRING "Folder under the install prefix that receives the multirig package")
install(TARGETS multirig_python LIBRARY DESTINATION ${MULTIRIG_PYTHON_INSTALL_DIR}/multirig
        COMPONENT python)
list(TRANSFORM MULTIRIG_PYTHON_FILES PREPEND ${MULTIRIG_PYTHON_PACKAGE}/)
install(FILES ${MULTIRIG_PYTHON_FILES} DESTINATION ${MULTIRIG_PYTHON_INSTALL_DIR}/multirig
        COMPONENT python)

if(MULTIRIG_TESTS)
    add_subdirectory(tests)
endif()

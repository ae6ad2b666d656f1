# The pytest suite of the Python module: one ctest test per test_*.py file (so that `ctest -j`
# runs them side by side), each checking the module against the CLI's results.
set(MULTIRIG_PYTHON_TEST_ENV
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
    "PYTHONDONTWRITEBYTECODE=1"
    "MULTIRIG_CLI=$<TARGET_FILE:multirig_cli>"
    "MULTIRIG_TEST_DATA=${PROJECT_SOURCE_DIR}/tests/data"
    "MULTIRIG_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "MULTIRIG_BUILD_DIR=${CMAKE_BINARY_DIR}")
if(MULTIRIG_SANITIZE)
    # The interpreter is not instrumented: the sanitizer runtimes must be loaded first. Python
    # keeps its objects until exit, which LeakSanitizer would report as leaks.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE asan_lib OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
                    OUTPUT_VARIABLE ubsan_lib OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND MULTIRIG_PYTHON_TEST_ENV "LD_PRELOAD=${asan_lib}:${ubsan_lib}"
         "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:halt_on_error=1")
endif()

file(GLOB MULTIRIG_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(test_file ${MULTIRIG_PYTHON_TESTS})
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME python.${test_name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    # pytest exits 5 when it collected no test: a file whose tests all vanished is reported as
    # skipped, not as passed.
    set_tests_properties(python.${test_name} PROPERTIES
        ENVIRONMENT "${MULTIRIG_PYTHON_TEST_ENV}" SKIP_RETURN_CODE 5 TIMEOUT 600)
endforeach()

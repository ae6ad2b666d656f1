find_package(GTest REQUIRED CONFIG)
include(GoogleTest)

# Real test files from outside the project, kept in tests/data (tests/data/README.md).
set(MULTIRIG_TEST_DATA "${PROJECT_SOURCE_DIR}/tests/data")

# Shared test helpers (temporary folders, running the CLI).
file(GLOB MULTIRIG_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(multirig_test_support STATIC ${MULTIRIG_TEST_SUPPORT})
target_include_directories(multirig_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(multirig_test_support PUBLIC multirig GTest::gtest multirig_warnings)
target_compile_definitions(multirig_test_support PUBLIC
    MULTIRIG_TEST_DATA="${MULTIRIG_TEST_DATA}"
    MULTIRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MULTIRIG_CLI="$<TARGET_FILE:multirig_cli>")

# One executable per *_test.cpp (tests/<layer>/ mirrors src/<layer>/), so that a concept's tests build and run on their own.
file(GLOB_RECURSE MULTIRIG_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_source ${MULTIRIG_TESTS})
    get_filename_component(test_name ${test_source} NAME_WE)
    add_executable(${test_name} ${test_source})
    target_link_libraries(${test_name} PRIVATE multirig_test_support GTest::gtest_main
                          multirig_warnings)
    add_dependencies(${test_name} multirig_cli)
    gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endforeach()

# The tune server's tests talk to it with cpp-httplib's client (with the definitions Debian's
# library was built with).
target_link_libraries(tune_server_test PRIVATE PkgConfig::HTTPLIB)
target_link_libraries(tune_frames_test PRIVATE PkgConfig::HTTPLIB)

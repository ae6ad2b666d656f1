cmake_minimum_required(VERSION 3.25)
project(multirig VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(MULTIRIG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MULTIRIG_TESTS "Build the tests" ON)
option(MULTIRIG_BENCH "Build the benchmarks" ON)
option(MULTIRIG_PYTHON "Build the Python module (import multirig) when pybind11 is found" ON)
option(MULTIRIG_LTO "Release: link-time optimisation of the CLI and the Python module" ON)

find_package(OpenEXR 3.1 REQUIRED CONFIG)
find_package(Imath REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(nlohmann_json 3.10 REQUIRED CONFIG)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
# libdeflate inflates the deep reader's ZIP/ZIPS chunks (exr_zip.h); Debian 12 ships no CMake
# package for it, only pkg-config's.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# OpenColorIO 2.1: the previews' display transform (io/display_transform.h). By pkg-config:
# Debian 12's CMake package file sits in /usr/share/cmake and derives a wrong prefix from there.
pkg_check_modules(OPENCOLORIO REQUIRED IMPORTED_TARGET OpenColorIO>=2.1)
# cpp-httplib: the loopback server of `multirig tune` (app/tune_server.h). Debian's is split, a
# header and a shared library built with OpenSSL, zlib and brotli: its pkg-config file gives the
# definitions the header must be read with.
pkg_check_modules(HTTPLIB IMPORTED_TARGET cpp-httplib)
find_path(HTTPLIB_INCLUDE_DIR httplib.h HINTS ${HTTPLIB_INCLUDE_DIRS})
if(NOT HTTPLIB_FOUND OR NOT HTTPLIB_INCLUDE_DIR)
    message(FATAL_ERROR "multirig: cpp-httplib (httplib.h, cpp-httplib.pc) not found: install "
                        "Debian's libcpp-httplib-dev (scripts/install-deps.sh)")
endif()

# Warnings (and sanitizers) for the project's own code only.
add_library(multirig_warnings INTERFACE)
target_compile_options(multirig_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(MULTIRIG_SANITIZE)
    # GCC 12 reports false -Wmaybe-uninitialized inside libstdc++ (std::regex, std::function)
    # when instrumenting; the Release build keeps the warning.
    target_compile_options(multirig_warnings INTERFACE -fsanitize=address,undefined
                           -fno-sanitize-recover=all -fno-omit-frame-pointer
                           -Wno-maybe-uninitialized)
    target_link_options(multirig_warnings INTERFACE -fsanitize=address,undefined)
endif()

# One folder per layer, one file per concept; the list is globbed so that adding a concept is adding
# its file.
file(GLOB_RECURSE MULTIRIG_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
# The tune page (src/app/tune/page/: HTML, CSS, JavaScript) built into the library as C++ bytes,
# so that the page works offline and the binary needs no file beside it (app/tune_page.h).
file(GLOB MULTIRIG_TUNE_PAGE CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/app/tune/page/*)
set(MULTIRIG_TUNE_PAGE_CPP ${CMAKE_BINARY_DIR}/generated/tune_page_assets.cpp)
add_custom_command(OUTPUT ${MULTIRIG_TUNE_PAGE_CPP}
    COMMAND ${CMAKE_COMMAND} -DOUT=${MULTIRIG_TUNE_PAGE_CPP} -DDIR=${PROJECT_SOURCE_DIR}/src/app/tune/page
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    DEPENDS ${MULTIRIG_TUNE_PAGE} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    COMMENT "Embedding the tune page")
add_library(multirig STATIC ${MULTIRIG_SOURCES} ${MULTIRIG_TUNE_PAGE_CPP})
add_library(multirig::multirig ALIAS multirig)
# The Python module links the static library into a shared object.
set_target_properties(multirig PROPERTIES POSITION_INDEPENDENT_CODE ${MULTIRIG_PYTHON})
target_include_directories(multirig PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(multirig PUBLIC MULTIRIG_VERSION="${PROJECT_VERSION}")
target_link_libraries(multirig
    PUBLIC OpenEXR::OpenEXR OpenEXR::OpenEXRCore Imath::Imath TBB::tbb nlohmann_json::nlohmann_json
    PRIVATE PNG::PNG PkgConfig::OPENCOLORIO PkgConfig::LIBDEFLATE Threads::Threads
            multirig_warnings)
# Only the server's file reads httplib.h (with the definitions Debian's library was built with).
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/app/tune/tune_server.cpp PROPERTIES
                            COMPILE_OPTIONS "${HTTPLIB_CFLAGS}")
target_link_libraries(multirig PRIVATE ${HTTPLIB_LINK_LIBRARIES})

file(GLOB MULTIRIG_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cli/*.cpp)
add_executable(multirig_cli ${MULTIRIG_CLI_SOURCES})
set_target_properties(multirig_cli PROPERTIES OUTPUT_NAME multirig)
target_link_libraries(multirig_cli PRIVATE multirig CLI11::CLI11 multirig_warnings)

# Link-time optimisation: a blend hit passes through functions of several files (the split, the
# weights, the mix), which only the link can inline into one another (fog's compositing 17%
# faster, docs/benchmarks.md). Release only: the sanitizer and fuzzing builds keep their plain
# code. GCC only: its objects can be fat (plain code beside the optimiser's), so the test
# programs link the plain code as before, without an optimising link each (Clang's cannot, here).
set(MULTIRIG_USE_LTO OFF)
if(MULTIRIG_LTO AND CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT MULTIRIG_SANITIZE
   AND NOT MULTIRIG_FUZZ AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    include(CheckIPOSupported)
    check_ipo_supported(RESULT MULTIRIG_USE_LTO OUTPUT ipo_message LANGUAGES CXX)
    if(NOT MULTIRIG_USE_LTO)
        message(STATUS "multirig: no link-time optimisation (${ipo_message})")
    endif()
endif()
message(STATUS "multirig: link-time optimisation ${MULTIRIG_USE_LTO} (Release builds with GCC)")
if(MULTIRIG_USE_LTO)
    set_target_properties(multirig multirig_cli PROPERTIES INTERPROCEDURAL_OPTIMIZATION ON)
    target_compile_options(multirig PRIVATE -ffat-lto-objects)
endif()

if(MULTIRIG_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(MULTIRIG_PYTHON)
    add_subdirectory(python)
endif()
if(MULTIRIG_BENCH)
    find_package(benchmark REQUIRED CONFIG)
    add_subdirectory(bench)
endif()
if(MULTIRIG_FUZZ)
    add_subdirectory(fuzz)
endif()

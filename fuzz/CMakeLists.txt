# libFuzzer harnesses (docs: fuzz/README.md). Configured only with -DMULTIRIG_FUZZ=ON and clang;
# scripts/fuzz.sh makes such a build in build-fuzz/ (library and harnesses only).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MULTIRIG_FUZZ needs clang: CC=clang CXX=clang++ cmake ... -DMULTIRIG_FUZZ=ON")
endif()

# The library gets coverage instrumentation and the sanitizers; a UBSan report aborts, so that
# libFuzzer keeps the input. OpenEXR, TBB and nlohmann-json code compiled into the system
# libraries is not instrumented (header code such as nlohmann's parser is).
set(MULTIRIG_FUZZ_SANITIZERS address,undefined)
set(MULTIRIG_FUZZ_FLAGS -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
target_compile_options(multirig PRIVATE -fsanitize=fuzzer-no-link,${MULTIRIG_FUZZ_SANITIZERS}
                       ${MULTIRIG_FUZZ_FLAGS})

foreach(harness reader shot scene frame_pattern)
    add_executable(fuzz_${harness} ${harness}_fuzzer.cpp)
    target_link_libraries(fuzz_${harness} PRIVATE multirig multirig_warnings)
    target_compile_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer,${MULTIRIG_FUZZ_SANITIZERS}
                           ${MULTIRIG_FUZZ_FLAGS})
    target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer,${MULTIRIG_FUZZ_SANITIZERS})
endforeach()

# Writes the committed seeds of fuzz/corpus/reader (run once by hand, see fuzz/README.md).
find_package(GTest CONFIG)
if(GTest_FOUND)
    add_executable(fuzz_make_reader_seeds EXCLUDE_FROM_ALL make_reader_seeds.cpp)
    target_include_directories(fuzz_make_reader_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    target_link_libraries(fuzz_make_reader_seeds PRIVATE multirig GTest::gtest multirig_warnings)
    target_compile_options(fuzz_make_reader_seeds PRIVATE -fsanitize=${MULTIRIG_FUZZ_SANITIZERS})
    target_link_options(fuzz_make_reader_seeds PRIVATE -fsanitize=${MULTIRIG_FUZZ_SANITIZERS})
endif()

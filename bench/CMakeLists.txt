file(GLOB MULTIRIG_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(bench_source ${MULTIRIG_BENCHES})
    get_filename_component(bench_name ${bench_source} NAME_WE)
    add_executable(${bench_name} ${bench_source})
    target_link_libraries(${bench_name} PRIVATE multirig benchmark::benchmark multirig_warnings)
    target_compile_definitions(${bench_name} PRIVATE
        MULTIRIG_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
endforeach()

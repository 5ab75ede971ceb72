# Google Benchmark targets; built in every configuration so that a figure in a note can be rerun:
#   build/release/benchmarks/bench_estimator
add_executable(bench_estimator estimator_bench.cpp)
target_link_libraries(bench_estimator PRIVATE tvac_analysis benchmark::benchmark tvac_options)

# A smoke run in the test suite keeps the benchmarks compiling and running; the figures come
# from a release build run by hand.
add_test(NAME bench_estimator_smoke
         COMMAND bench_estimator --benchmark_filter=Step --benchmark_min_time=0.01)

add_executable(bench_drivers drivers_bench.cpp)
target_link_libraries(bench_drivers PRIVATE tvac_drivers tvac_sim benchmark::benchmark tvac_options)
add_test(NAME bench_drivers_smoke
         COMMAND bench_drivers --benchmark_filter=Parser --benchmark_min_time=0.01)

add_executable(bench_live live_bench.cpp)
target_link_libraries(bench_live PRIVATE tvac_bench tvac_sim tvac_simulate tvac_lab tvac_lab_link
                      tvac_reports benchmark::benchmark tvac_options)
target_compile_definitions(bench_live PRIVATE TVAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           TVAC_BENCH_EXE="$<TARGET_FILE:tvac-bench>")
add_test(NAME bench_live_smoke
         COMMAND bench_live --benchmark_filter=RecorderInsert --benchmark_min_time=0.01)

add_executable(bench_report report_bench.cpp)
target_link_libraries(bench_report PRIVATE tvac_reports benchmark::benchmark tvac_options)
target_compile_definitions(bench_report PRIVATE TVAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME bench_report_smoke
         COMMAND bench_report --benchmark_filter=BM_Report/1500)

add_executable(bench_gui gui_bench.cpp)
target_link_libraries(bench_gui PRIVATE tvac_gui tvac_simulate benchmark::benchmark tvac_options)
target_compile_definitions(bench_gui PRIVATE TVAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME bench_gui_smoke COMMAND bench_gui --benchmark_filter=PanOneHour
         --benchmark_min_time=0.01)

add_executable(bench_calibration calibration_bench.cpp)
target_link_libraries(bench_calibration PRIVATE tvac_analysis_identify benchmark::benchmark
                      tvac_options)
add_test(NAME bench_calibration_smoke
         COMMAND bench_calibration --benchmark_filter=BM_Identify/0)

# The lab's figures: against a broker and a database of its own (or TVAC_LAB_DIR's).
add_executable(bench_lab lab_bench.cpp)
target_link_libraries(bench_lab PRIVATE tvac_lab SQLite::SQLite3 benchmark::benchmark tvac_options)
target_compile_definitions(bench_lab PRIVATE TVAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           TVAC_BENCH_EXE="$<TARGET_FILE:tvac-bench>")
add_dependencies(bench_lab tvac-bench)
add_test(NAME bench_lab_smoke COMMAND bench_lab --benchmark_filter=BM_Sync/1000
         --benchmark_min_time=0.01)
set_tests_properties(bench_lab_smoke PROPERTIES FIXTURES_REQUIRED lab_servers RESOURCE_LOCK lab
                     ENVIRONMENT TVAC_LAB_DIR=${CMAKE_BINARY_DIR}/lab-servers)

# The lab at scale: N benches at 1 Hz and 50 Hz into one broker and one database for S s of real
# time (docs/lab.md, "Scale"); the smoke run is 3 benches for 5 s.
add_executable(bench_lab_scale lab_scale_bench.cpp)
target_link_libraries(bench_lab_scale PRIVATE tvac_lab benchmark::benchmark tvac_options)
target_compile_definitions(bench_lab_scale PRIVATE TVAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           TVAC_BENCH_EXE="$<TARGET_FILE:tvac-bench>")
add_dependencies(bench_lab_scale tvac-bench)
add_test(NAME bench_lab_scale_smoke COMMAND bench_lab_scale --benchmark_filter=BM_LabScale/2/1/5)
set_tests_properties(bench_lab_scale_smoke PROPERTIES FIXTURES_REQUIRED lab_servers
                     RESOURCE_LOCK lab ENVIRONMENT TVAC_LAB_DIR=${CMAKE_BINARY_DIR}/lab-servers)

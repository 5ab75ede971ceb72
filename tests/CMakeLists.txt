include(GoogleTest)
find_package(PkgConfig REQUIRED)
pkg_check_modules(libmodbus REQUIRED IMPORTED_TARGET libmodbus)
find_program(TVAC_MBPOLL mbpoll REQUIRED)

# One test executable per module; each test names the behaviour it proves.
function(tvac_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main tvac_options)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # Paths of the programs the tests drive, compiled in.
  target_compile_definitions(${name} PRIVATE TVAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             TVAC_BENCH_EXE="$<TARGET_FILE:tvac-bench>"
                             TVAC_SIM_EXE="$<TARGET_FILE:tvac-sim>" TVAC_MBPOLL_EXE="${TVAC_MBPOLL}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST)
endfunction()

tvac_test(test_estimator
  SOURCES estimator/thermal_model_test.cpp estimator/disturbance_observer_test.cpp
          estimator/sensor_estimator_test.cpp estimator/metrics_test.cpp
          estimator/model_file_test.cpp estimator/kalman_test.cpp estimator/registry_test.cpp
          estimator/kalman_reference_test.cpp estimator/information_bound_test.cpp
          estimator/sensor_offsets_test.cpp estimator/envelope_test.cpp
  LIBS tvac_estimator tvac_model_io)

tvac_test(test_profiles
  SOURCES profiles/isa_test.cpp profiles/mission_test.cpp profiles/profile_test.cpp
  LIBS tvac_profiles)

tvac_test(test_identify
  SOURCES estimator/identify_test.cpp
  LIBS tvac_identify tvac_twin tvac_profiles)

tvac_test(test_twin
  SOURCES twin/twin_test.cpp
  LIBS tvac_twin tvac_model_io)

tvac_test(test_campaign
  SOURCES campaign/campaign_test.cpp
  LIBS tvac_campaign)

tvac_test(test_analysis
  SOURCES analysis/log_replay_test.cpp analysis/suite_test.cpp
  LIBS tvac_analysis_identify SQLite::SQLite3 nlohmann_json::nlohmann_json)
add_dependencies(test_analysis tvac-bench)

tvac_test(test_bench
  SOURCES bench/cli_test.cpp bench/freshness_test.cpp bench/malformed_inputs_test.cpp
          bench/plausibility_test.cpp bench/run_cli_test.cpp
  LIBS tvac_bench SQLite::SQLite3 nlohmann_json::nlohmann_json)
add_dependencies(test_bench tvac-bench tvac-sim)

tvac_test(test_reports
  SOURCES reports/report_test.cpp
  LIBS tvac_reports tvac_bench SQLite::SQLite3 nlohmann_json::nlohmann_json)
add_dependencies(test_reports tvac-bench)

# The GUI tests have their own main (a QApplication on the offscreen platform).
find_package(Qt6 REQUIRED COMPONENTS Test)
add_executable(test_gui gui/gui_test.cpp)
target_link_libraries(test_gui PRIVATE tvac_gui tvac_simulate Qt6::Test GTest::gtest tvac_options)
target_compile_definitions(test_gui PRIVATE TVAC_ARTIFACT_DIR="${CMAKE_BINARY_DIR}/test-artifacts")
gtest_discover_tests(test_gui DISCOVERY_MODE PRE_TEST)

tvac_test(test_drivers
  SOURCES drivers/transport_test.cpp drivers/payload_protocol_test.cpp drivers/payload_format_test.cpp
          drivers/instrument_protocols_test.cpp drivers/libmodbus_peer_test.cpp
          drivers/scripted_device_test.cpp drivers/rtu_silence_test.cpp
  LIBS tvac_drivers util PkgConfig::libmodbus)

# The libserialport path against a pty needs an ioctl() shim that only this executable carries.
tvac_test(test_serialport_pty
  SOURCES drivers/serialport_pty_test.cpp
  LIBS tvac_drivers util)

tvac_test(test_sim
  SOURCES sim/drivers_vs_sim_test.cpp sim/faults_test.cpp sim/peers_test.cpp
          sim/sequencer_test.cpp sim/calibration_test.cpp sim/line_upsets_test.cpp
          sim/links_test.cpp
  LIBS tvac_sim tvac_drivers tvac_bench tvac_analysis_identify tvac_report_data SQLite::SQLite3
       nlohmann_json::nlohmann_json)
add_dependencies(test_sim tvac-bench)

# The lab against real servers: the fixture starts a Mosquitto broker and a PostgreSQL 15 cluster
# of its own (scripts/lab-servers.sh, on free ports, in the build folder) and stops them after.
# The lab's tests share them and stop and restart them, so they run one at a time.
set(TVAC_LAB_DIR ${CMAKE_BINARY_DIR}/lab-servers)
add_test(NAME lab_servers_start
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/lab-servers.sh fresh ${TVAC_LAB_DIR})
add_test(NAME lab_servers_stop
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/lab-servers.sh remove ${TVAC_LAB_DIR})
set_tests_properties(lab_servers_start PROPERTIES FIXTURES_SETUP lab_servers RESOURCE_LOCK lab)
set_tests_properties(lab_servers_stop PROPERTIES FIXTURES_CLEANUP lab_servers RESOURCE_LOCK lab)
add_executable(test_lab lab/lab_test.cpp)
target_link_libraries(test_lab PRIVATE tvac_lab tvac_bench GTest::gtest GTest::gtest_main tvac_options
                      nlohmann_json::nlohmann_json)
target_include_directories(test_lab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_lab PRIVATE TVAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           TVAC_BENCH_EXE="$<TARGET_FILE:tvac-bench>" TVAC_LAB_DIR="${TVAC_LAB_DIR}")
add_dependencies(test_lab tvac-bench)
gtest_discover_tests(test_lab DISCOVERY_MODE PRE_TEST
                     PROPERTIES FIXTURES_REQUIRED lab_servers RESOURCE_LOCK lab TIMEOUT 180)

# Its own program: it interposes malloc to count the estimators' allocations.
tvac_test(test_allocations SOURCES estimator/allocations_test.cpp LIBS tvac_estimator)

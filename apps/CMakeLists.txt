# The programs (tvac-bench, tvac-sim, tvac-bench-gui), built into build/<type>/bin, and the little
# they share: tvac_cli, the command lines on CLI11 (Debian libcli11-dev: help, subcommands and
# option parsing are a solved problem; our own parser was one more thing to keep right), and
# tvac_simulate, which starts a campaign's instruments simulated: only the programs that offer
# --simulate link it (and through it the simulators).
find_package(CLI11 2 REQUIRED)

add_library(tvac_cli cli/cli.cpp)
target_include_directories(tvac_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_cli PUBLIC tvac_common PRIVATE CLI11::CLI11 tvac_options)

add_library(tvac_simulate start_simulators.cpp)
target_include_directories(tvac_simulate PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_simulate PUBLIC tvac_bench tvac_sim PRIVATE tvac_options)

# tvac_lab_link: a run's link to the lab (telemetry and sync) as the bench's observer.
add_library(tvac_lab_link lab_link.cpp)
target_include_directories(tvac_lab_link PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_lab_link PUBLIC tvac_bench PRIVATE tvac_lab tvac_options)

add_executable(tvac-bench
  tvac-bench/main.cpp tvac-bench/lab.cpp tvac-bench/shared.cpp
  tvac-bench/run.cpp tvac-bench/report.cpp tvac-bench/export.cpp tvac-bench/replay.cpp
  tvac-bench/offline.cpp tvac-bench/simulate.cpp tvac-bench/identify.cpp tvac-bench/tune.cpp tvac-bench/calibrate.cpp
  tvac-bench/profile.cpp tvac-bench/mission.cpp tvac-bench/model.cpp tvac-bench/ports.cpp tvac-bench/suite.cpp)
target_link_libraries(tvac-bench PRIVATE tvac_cli tvac_bench tvac_analysis_identify tvac_reports
                      tvac_simulate tvac_lab tvac_lab_link tvac_options)

add_executable(tvac-sim tvac-sim.cpp)
target_link_libraries(tvac-sim PRIVATE tvac_cli tvac_sim tvac_model_io tvac_options)

add_executable(tvac-bench-gui tvac-bench-gui.cpp)
target_link_libraries(tvac-bench-gui PRIVATE tvac_cli tvac_gui tvac_simulate tvac_lab_link
                      tvac_options)

set_target_properties(tvac-bench tvac-sim tvac-bench-gui PROPERTIES
                      RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

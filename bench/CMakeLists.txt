# tvac_bench: composes the estimator, profiles and twin: logs, replay, the offline campaign.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/version.h @ONLY)
add_library(tvac_bench log_csv.cpp replay.cpp tables.cpp offline.cpp campaign.cpp settings.cpp freshness.cpp sequencer.cpp
            campaign_run.cpp record_io.cpp
            instrument_session.cpp)
target_include_directories(tvac_bench PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tvac_bench PUBLIC tvac_estimator tvac_model_io tvac_profiles tvac_twin
                      tvac_drivers tvac_record
                      PRIVATE tvac_options)

# Identification data from logs and records, for identify, tune and the calibration tests.
add_library(tvac_bench_identify identify_data.cpp)
target_link_libraries(tvac_bench_identify PUBLIC tvac_bench tvac_identify PRIVATE tvac_options)

add_executable(tvac-bench main.cpp)
target_link_libraries(tvac-bench PRIVATE tvac_bench tvac_bench_identify tvac_reports tvac_simulate
                      tvac_options)

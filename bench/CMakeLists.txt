# tvac_bench: composes the estimator, profiles and twin: logs, replay, the offline campaign.
add_library(tvac_bench log_csv.cpp replay.cpp suite.cpp tables.cpp offline.cpp campaign.cpp freshness.cpp sequencer.cpp
            campaign_run.cpp record_io.cpp
            instrument_session.cpp)
target_include_directories(tvac_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_bench PUBLIC tvac_estimator tvac_model_io tvac_profiles tvac_twin
                      tvac_drivers tvac_record
                      PRIVATE tvac_options nlohmann_json::nlohmann_json)

# Identification data from logs and records, for identify, tune and the calibration tests.
add_library(tvac_bench_identify identify_data.cpp calibration.cpp suite_calibration.cpp suite_tune.cpp)
target_link_libraries(tvac_bench_identify PUBLIC tvac_bench tvac_identify PRIVATE tvac_options)

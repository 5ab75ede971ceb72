# tvac_analysis: the offline work: log files, replay of logs and records, the offline campaign on
# the twin, the scenario suite. tvac_analysis_identify: identification data from logs and
# records, the suite's tuning and calibration flows (Ceres and NLopt, through tvac_identify).
add_library(tvac_analysis log_csv.cpp replay.cpp suite.cpp tables.cpp offline.cpp record_io.cpp
            soak_offsets.cpp)
target_include_directories(tvac_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_analysis PUBLIC tvac_campaign tvac_estimator tvac_model_io tvac_twin
                      tvac_record PRIVATE tvac_options nlohmann_json::nlohmann_json)

add_library(tvac_analysis_identify identify_data.cpp calibration.cpp suite_calibration.cpp
            suite_tune.cpp)
target_link_libraries(tvac_analysis_identify PUBLIC tvac_analysis tvac_identify PRIVATE tvac_options)

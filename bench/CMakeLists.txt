# tvac_bench: the live run only: the instruments of a campaign, the tick (read -> update ->
# write), freshness, safety limits, the safe state, and the campaign run around it.
add_library(tvac_bench instruments.cpp io_worker.cpp link.cpp freshness.cpp live_estimators.cpp
            safety.cpp safe_state.cpp command_watch.cpp disturbances.cpp sequencer.cpp
            campaign_run.cpp instrument_session.cpp)
target_include_directories(tvac_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_bench PUBLIC tvac_campaign tvac_estimator tvac_model_io tvac_profiles
                      tvac_drivers tvac_record PRIVATE tvac_options)

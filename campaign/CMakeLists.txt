# tvac_campaign: the campaign file (one parser per section), its acceptance and safety limits and
# their evaluation, and the paper's Table 5 view of a campaign's results. Below both the live run
# (bench/) and the offline work (analysis/).
add_library(tvac_campaign campaign.cpp limits.cpp table5.cpp)
target_include_directories(tvac_campaign PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_campaign PUBLIC tvac_estimator tvac_model_io tvac_profiles tvac_drivers
                      PRIVATE tvac_options)

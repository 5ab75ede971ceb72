# tvac_twin: the offline payload twin (plant physics + sampling), shared later by tvac-sim.
add_library(tvac_twin plant.cpp twin.cpp)
target_include_directories(tvac_twin PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_twin PUBLIC tvac_estimator tvac_profiles PRIVATE Boost::headers
                      tvac_options)

# The programs, and the little they share. tvac_simulate starts a campaign's instruments
# simulated: only the programs that offer --simulate link it (and through it the simulators).
add_library(tvac_simulate simulators.cpp)
target_include_directories(tvac_simulate PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_simulate PUBLIC tvac_bench tvac_sim PRIVATE tvac_options)

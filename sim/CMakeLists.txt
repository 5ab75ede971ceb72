# tvac_sim: instrument simulators on pseudo-terminals over one shared plant. They write their own
# wire bytes: nothing here includes a driver's header (a codec bug cannot cancel itself out: the
# payload's declared formats are shared as declarations, each side has its own codec); a
# simulator is found by the name of the driver it stands in for (sim/registry.cpp).
add_library(tvac_sim world.cpp f4t_sim.cpp espec_sim.cpp tpg_sim.cpp fluke1529_sim.cpp daq970a_sim.cpp payload_sim.cpp
            registry.cpp server.cpp)
target_include_directories(tvac_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_sim PUBLIC tvac_twin tvac_common tvac_payload_formats
  PRIVATE util nlohmann_json::nlohmann_json tvac_options)

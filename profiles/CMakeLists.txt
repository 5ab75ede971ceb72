# tvac_profiles: ISA, UAV missions, chamber profiles and their files.
add_library(tvac_profiles isa.cpp mission.cpp chamber_profile.cpp profile_file.cpp)
target_include_directories(tvac_profiles PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_profiles PUBLIC tvac_common PRIVATE tvac_options)
tvac_embed(tvac_profiles profiles
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test1.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test2.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test3.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/radiosonde.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/sinusoid.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/step.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/pressure-cycle.toml)

# tvac_payload_formats: payload telemetry formats declared in files (docs/payload-formats.md),
# their checks, and the shipped ones (embedded). The driver decodes by them, the simulator
# encodes by them; each with a codec of its own.
add_library(tvac_payload_formats format.cpp mavlink.cpp)
target_include_directories(tvac_payload_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_payload_formats PUBLIC tvac_common PRIVATE Boost::headers tvac_options)
tvac_embed(tvac_payload_formats payload_formats
  ${CMAKE_CURRENT_SOURCE_DIR}/data/tvp.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/csv.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/nmea-kv.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/json-lines.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/binary.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/mavlink.toml
  ${CMAKE_CURRENT_SOURCE_DIR}/data/mavlink-named.toml)

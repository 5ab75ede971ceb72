# tvac_common: input errors, the number rule, the TOML reader shared by campaign, model and
# profile files, the event kinds, the version. Knows only the standard library and toml++.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/version.h @ONLY)
add_library(tvac_common toml_reader.cpp text_file.cpp event_kinds.cpp url.cpp)
target_include_directories(tvac_common PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tvac_common PRIVATE tomlplusplus::tomlplusplus tvac_options)

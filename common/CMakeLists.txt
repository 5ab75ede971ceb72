# tvac_common: input errors and the TOML reader shared by model, profile (and later campaign)
# files. Knows only the standard library and toml++.
add_library(tvac_common toml_reader.cpp text_file.cpp args.cpp event_kinds.cpp number_rule.cpp)
target_include_directories(tvac_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_common PRIVATE tomlplusplus::tomlplusplus tvac_options)

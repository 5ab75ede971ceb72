# libFuzzer targets, one per parser (TVAC_FUZZ=ON, clang only: the "fuzz" preset). The libraries
# they call are built with -fsanitize=fuzzer-no-link,address,undefined (cmake/TvacTargets.cmake),
# so libFuzzer sees the parsers' coverage, not only the harness's. scripts/fuzz.sh runs them all.
function(tvac_fuzzer name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN} tvac_options)
  add_dependencies(fuzzers ${name})
endfunction()

add_custom_target(fuzzers)
tvac_fuzzer(fuzz_payload payload_fuzz.cpp tvac_drivers)
tvac_fuzzer(fuzz_f4t f4t_fuzz.cpp tvac_drivers)
tvac_fuzzer(fuzz_ascii ascii_fuzz.cpp tvac_drivers)
tvac_fuzzer(fuzz_campaign campaign_fuzz.cpp tvac_campaign)
tvac_fuzzer(fuzz_profile profile_fuzz.cpp tvac_profiles)
tvac_fuzzer(fuzz_model model_fuzz.cpp tvac_model_io)
tvac_fuzzer(fuzz_log log_fuzz.cpp tvac_analysis)
tvac_fuzzer(fuzz_payload_formats payload_formats_fuzz.cpp tvac_drivers)
tvac_fuzzer(fuzz_payload_format_file payload_format_file_fuzz.cpp tvac_payload_formats)

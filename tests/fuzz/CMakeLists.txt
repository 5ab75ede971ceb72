# libFuzzer targets, one per parser (TVAC_FUZZ=ON, clang only: the "fuzz" preset).
function(tvac_fuzzer name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE tvac_drivers)
endfunction()

tvac_fuzzer(fuzz_payload payload_fuzz.cpp)
tvac_fuzzer(fuzz_f4t f4t_fuzz.cpp)
tvac_fuzzer(fuzz_ascii ascii_fuzz.cpp)

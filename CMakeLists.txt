cmake_minimum_required(VERSION 3.25)
project(tvac-bench VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Thermal-vacuum chamber test bench controller")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TVAC_WERROR "Treat compiler warnings as errors" OFF)
option(TVAC_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(TVAC_BUILD_TESTS "Build tests and benchmarks" ON)
option(TVAC_FUZZ "Build the libFuzzer targets (clang)" OFF)

include(cmake/TvacTargets.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(SQLite3 REQUIRED)

add_subdirectory(common)
add_subdirectory(estimator)
add_subdirectory(profiles)
add_subdirectory(twin)
add_subdirectory(drivers)
add_subdirectory(bench)

if(TVAC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
  add_subdirectory(benchmarks)
endif()
if(TVAC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

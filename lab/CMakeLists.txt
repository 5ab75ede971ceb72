# tvac_lab: the lab (docs/lab.md): live telemetry to an MQTT broker (libmosquitto), the lab's
# PostgreSQL database (libpqxx: the schema, the sync of records into it, the lab's run queries),
# the passwords from the environment or an owner-only file.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(libmosquitto REQUIRED IMPORTED_TARGET libmosquitto)
pkg_check_modules(libpqxx REQUIRED IMPORTED_TARGET libpqxx)
add_library(tvac_lab secrets.cpp payloads.cpp mqtt_client.cpp telemetry.cpp lab_database.cpp
            watcher.cpp)
target_include_directories(tvac_lab PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_lab PUBLIC tvac_record tvac_common
                      PRIVATE PkgConfig::libmosquitto PkgConfig::libpqxx Threads::Threads nlohmann_json::nlohmann_json
                      tvac_options)

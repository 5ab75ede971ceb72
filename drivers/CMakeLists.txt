# tvac_drivers: transports chosen by connection string, one folder per instrument
# (instrument = lifecycle, protocol = pure framing), and a registry of drivers by name.
find_package(PkgConfig REQUIRED)
pkg_check_modules(libserialport REQUIRED IMPORTED_TARGET libserialport)

add_library(tvac_drivers
  transport/connection.cpp
  transport/pty_transport.cpp
  transport/serialport_transport.cpp
)
target_include_directories(tvac_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_drivers PRIVATE PkgConfig::libserialport tvac_options)

# tvac_drivers: transports chosen by connection string, one folder per instrument
# (instrument = lifecycle, protocol = pure framing), and a registry of drivers by name.
find_package(PkgConfig REQUIRED)
pkg_check_modules(libserialport REQUIRED IMPORTED_TARGET libserialport)

add_library(tvac_drivers
  transport/connection.cpp
  transport/pty_transport.cpp
  transport/tcp_transport.cpp
  transport/fd_io.cpp
  transport/serialport_transport.cpp
  transport/line_reader.cpp
  transport/rtu_silence.cpp
  instrument.cpp
  registry.cpp
  payload/protocol.cpp
  payload/instrument.cpp
  pfeiffer_tpg/instrument.cpp
  fluke_1529/instrument.cpp
  espec/instrument.cpp
  watlow_f4t/protocol.cpp
  watlow_f4t/instrument.cpp
  pfeiffer_tpg/protocol.cpp
  fluke_1529/protocol.cpp
  keysight_daq970a/protocol.cpp
  keysight_daq970a/instrument.cpp
  espec/protocol.cpp
)
target_include_directories(tvac_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_drivers PUBLIC tvac_payload_formats
  PRIVATE PkgConfig::libserialport Boost::headers nlohmann_json::nlohmann_json tvac_options)

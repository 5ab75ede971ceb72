#pragma once
/// MAVLink 2 as a payload's telemetry (docs/payload-formats.md, "MAVLink 2"): the message
/// definitions a payload format may use, their wire layout and CRC_EXTRA, and the packet's
/// checksum. From the MAVLink serialization guide and message definitions (minimal.xml,
/// common.xml); there is no MAVLink library in Debian. Only the declarations: the driver parses
/// packets (drivers/payload/protocol.cpp), the simulator writes them (sim/payload_sim.cpp).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "payload_formats/format.h"

namespace tvac::payload_format::mavlink {

inline constexpr std::uint8_t kMagic = 0xFD;
inline constexpr std::size_t kHeaderBytes = 10;  ///< magic to the 24-bit message id
inline constexpr std::size_t kSignatureBytes = 13;
inline constexpr std::uint8_t kSignedFlag = 0x01;  ///< incompat_flags: a signature follows

struct MessageField {
  std::string name;
  std::string type;  ///< as in the XML: "uint32_t", "float", "char" (array_length > 0) ...
  FieldType wire_type = FieldType::kU8;  ///< for reading; char arrays as kU8
  std::size_t array_length = 0;
  std::size_t offset = 0;  ///< in the payload, in wire order
  bool extension = false;
};

struct Message {
  std::uint32_t id = 0;
  std::string name;
  std::vector<MessageField> fields;  ///< in wire order: by type size, extensions last
  std::size_t length = 0;            ///< the payload's bytes, extensions included
  std::uint8_t crc_extra = 0;
  const MessageField* field(std::string_view name) const;
};

/// The messages a payload format may name: HEARTBEAT (0), SCALED_PRESSURE (29),
/// NAMED_VALUE_FLOAT (251) and this project's TVAC_PAYLOAD (54300, docs/payload-formats.md).
const std::vector<Message>& messages();
const Message* findMessage(std::string_view name);
const Message* findMessage(std::uint32_t id);

/// CRC-16/MCRF4XX (MAVLink's X.25: poly 0x1021 reflected, init 0xFFFF) of `bytes`, from `crc`.
std::uint16_t x25(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);
/// A message's CRC_EXTRA from its definition (its name and non-extension fields in wire order).
std::uint8_t crcExtra(const Message& m);

}  // namespace tvac::payload_format::mavlink

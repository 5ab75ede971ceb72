#include "drivers/watlow_f4t/protocol.h"

#include <array>
#include <bit>
#include <boost/crc.hpp>
#include <cstring>

namespace tvac::drivers::f4t {
namespace {

void put16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v & 0xFF));
}

std::uint16_t get16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint16_t>((b[at] << 8) | b[at + 1]);
}

std::vector<std::uint8_t> withCrc(std::vector<std::uint8_t> frame) {
  const std::uint16_t crc = crc16Modbus(frame);
  frame.push_back(static_cast<std::uint8_t>(crc & 0xFF));  // low byte first
  frame.push_back(static_cast<std::uint8_t>(crc >> 8));
  return frame;
}

}  // namespace

std::uint16_t crc16Modbus(std::span<const std::uint8_t> bytes) {
  boost::crc_optimal<16, 0x8005, 0xFFFF, 0, true, true> crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

std::vector<std::uint8_t> rtuToTcp(std::span<const std::uint8_t> rtu, std::uint16_t transaction) {
  const auto pdu = rtu.subspan(1, rtu.size() - 3);  // without the address and the CRC
  const auto length = static_cast<std::uint16_t>(pdu.size() + 1);
  std::vector<std::uint8_t> out(kMbapBytes + pdu.size());
  out[0] = static_cast<std::uint8_t>(transaction >> 8);
  out[1] = static_cast<std::uint8_t>(transaction & 0xFF);
  out[2] = out[3] = 0;  // protocol id: Modbus
  out[4] = static_cast<std::uint8_t>(length >> 8);
  out[5] = static_cast<std::uint8_t>(length & 0xFF);
  out[6] = rtu[0];  // the unit id
  std::copy(pdu.begin(), pdu.end(), out.begin() + kMbapBytes);
  return out;
}

std::size_t tcpPduLength(std::span<const std::uint8_t> h) {
  if (h.size() < kMbapBytes || h[2] != 0 || h[3] != 0) return 0;
  const std::size_t length = static_cast<std::size_t>(h[4] << 8 | h[5]);
  return length >= 2 && length <= 254 ? length - 1 : 0;
}

std::vector<std::uint8_t> tcpToRtu(std::span<const std::uint8_t> adu) {
  std::vector<std::uint8_t> out(adu.begin() + kMbapBytes - 1, adu.end());  // unit id and PDU
  const auto crc = crc16Modbus(out);
  out.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  out.push_back(static_cast<std::uint8_t>(crc >> 8));
  return out;
}

std::vector<std::uint8_t> readHoldingRequest(std::uint8_t address, std::uint16_t reg,
                                             std::uint16_t count) {
  std::vector<std::uint8_t> f{address, kReadHolding};
  put16(f, reg);
  put16(f, count);
  return withCrc(std::move(f));
}

std::vector<std::uint8_t> writeSingleRequest(std::uint8_t address, std::uint16_t reg,
                                             std::uint16_t value) {
  std::vector<std::uint8_t> f{address, kWriteSingle};
  put16(f, reg);
  put16(f, value);
  return withCrc(std::move(f));
}

std::vector<std::uint8_t> writeMultipleRequest(std::uint8_t address, std::uint16_t reg,
                                               std::span<const std::uint16_t> values) {
  std::vector<std::uint8_t> f{address, kWriteMultiple};
  put16(f, reg);
  put16(f, static_cast<std::uint16_t>(values.size()));
  f.push_back(static_cast<std::uint8_t>(2 * values.size()));
  for (auto v : values) put16(f, v);
  return withCrc(std::move(f));
}

std::array<std::uint16_t, 2> floatToRegisters(float value) {
  const auto bits = std::bit_cast<std::uint32_t>(value);
  return {static_cast<std::uint16_t>(bits & 0xFFFF), static_cast<std::uint16_t>(bits >> 16)};
}

float registersToFloat(std::uint16_t low, std::uint16_t high) {
  return std::bit_cast<float>((static_cast<std::uint32_t>(high) << 16) | low);
}

std::vector<std::uint8_t> writeFloatRequest(std::uint8_t address, std::uint16_t reg, float value) {
  const auto regs = floatToRegisters(value);
  return writeMultipleRequest(address, reg, regs);
}

std::size_t replyLength(std::uint8_t function, std::span<const std::uint8_t> head) {
  if (head.size() < 3) return 3;
  if (head[1] == (function | 0x80)) return 5;
  if (function == kReadHolding) return 3 + static_cast<std::size_t>(head[2]) + 2;
  return 8;  // write single and write multiple echo address, function, register, value/count
}

std::optional<Reply> parseReply(std::span<const std::uint8_t> f, std::uint8_t address,
                                std::uint8_t function, std::string& error) {
  if (f.size() < 5) {
    error = "reply too short (" + std::to_string(f.size()) + " bytes)";
    return std::nullopt;
  }
  const std::uint16_t crc = static_cast<std::uint16_t>(f[f.size() - 2] | (f[f.size() - 1] << 8));
  if (crc16Modbus(f.first(f.size() - 2)) != crc) {
    error = "reply CRC mismatch";
    return std::nullopt;
  }
  if (f[0] != address) {
    error = "reply from address " + std::to_string(f[0]) + ", expected " + std::to_string(address);
    return std::nullopt;
  }
  Reply r;
  r.address = f[0];
  r.function = f[1] & 0x7F;
  if (r.function != function) {
    error = "reply to function " + std::to_string(r.function) + ", expected " +
            std::to_string(function);
    return std::nullopt;
  }
  if (f[1] & 0x80) {
    if (f.size() != 5) {
      error = "exception reply of " + std::to_string(f.size()) + " bytes";
      return std::nullopt;
    }
    r.exception = f[2];
    return r;
  }
  if (f.size() != replyLength(function, f)) {
    error = "reply length " + std::to_string(f.size()) + " does not match its byte count";
    return std::nullopt;
  }
  if (function == kReadHolding) {
    const std::size_t n = f[2];
    if (n % 2 != 0) {
      error = "odd byte count in a register read";
      return std::nullopt;
    }
    for (std::size_t i = 0; i < n / 2; ++i) r.registers.push_back(get16(f, 3 + 2 * i));
  } else {
    r.echo_register = get16(f, 2);
    r.echo_value = get16(f, 4);
  }
  return r;
}

std::string exceptionText(std::uint8_t code) {
  switch (code) {
    case 1:
      return "illegal function";
    case 2:
      return "illegal data address (no such register)";
    case 3:
      return "illegal data value (out of range)";
    case 4:
      return "slave device failure";
    case 5:
      return "acknowledge (busy, retry later)";
    case 6:
      return "slave device busy";
    default:
      return "exception " + std::to_string(code);
  }
}

}  // namespace tvac::drivers::f4t

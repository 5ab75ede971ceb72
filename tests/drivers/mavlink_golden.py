#!/usr/bin/env python3
"""Golden MAVLink 2 packets for tests/drivers/payload_format_test.cpp, written from the MAVLink
serialization guide (mavlink.io/en/guide/serialization.html) and the message definitions
(message_definitions/v1.0/minimal.xml, common.xml), independently of the bench's C++: the
CRC-16/MCRF4XX loop, the CRC_EXTRA of each message (its name and its non-extension fields in
wire order), fields sorted by type size, trailing zero bytes of the payload truncated.
Run: python3 tests/drivers/mavlink_golden.py"""
import struct

SIZES = {"uint64_t": 8, "int64_t": 8, "double": 8, "uint32_t": 4, "int32_t": 4, "float": 4,
         "uint16_t": 2, "int16_t": 2, "uint8_t": 1, "int8_t": 1, "char": 1,
         "uint8_t_mavlink_version": 1}
PACK = {"uint64_t": "Q", "int64_t": "q", "double": "d", "uint32_t": "I", "int32_t": "i",
        "float": "f", "uint16_t": "H", "int16_t": "h", "uint8_t": "B", "int8_t": "b",
        "uint8_t_mavlink_version": "B"}

# (id, name, [(type, name, array length)], [extension fields])
HEARTBEAT = (0, "HEARTBEAT", [("uint8_t", "type", 0), ("uint8_t", "autopilot", 0),
             ("uint8_t", "base_mode", 0), ("uint32_t", "custom_mode", 0),
             ("uint8_t", "system_status", 0), ("uint8_t_mavlink_version", "mavlink_version", 0)], [])
SCALED_PRESSURE = (29, "SCALED_PRESSURE", [("uint32_t", "time_boot_ms", 0), ("float", "press_abs", 0),
                   ("float", "press_diff", 0), ("int16_t", "temperature", 0)],
                   [("int16_t", "temperature_press_diff", 0)])
NAMED_VALUE_FLOAT = (251, "NAMED_VALUE_FLOAT", [("uint32_t", "time_boot_ms", 0), ("char", "name", 10),
                     ("float", "value", 0)], [])
TVAC_PAYLOAD = (54300, "TVAC_PAYLOAD", [("uint32_t", "time_boot_ms", 0), ("uint32_t", "seq", 0),
                ("float", "t0", 0), ("float", "t1", 0), ("float", "t2", 0), ("float", "t3", 0),
                ("float", "heater_w", 0), ("uint16_t", "status", 0)], [])


def x25(data, crc=0xFFFF):
    for b in data:
        tmp = b ^ (crc & 0xFF)
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def wire(fields):
    return sorted(fields, key=lambda f: -SIZES[f[0]])  # stable: declaration order within a size


def crc_extra(msg):
    _, name, fields, _ = msg
    crc = x25((name + " ").encode())
    for t, n, length in wire(fields):
        base = "uint8_t" if t == "uint8_t_mavlink_version" else t
        crc = x25((base + " ").encode(), crc)
        crc = x25((n + " ").encode(), crc)
        if length:
            crc = x25(bytes([length]), crc)
    return (crc & 0xFF) ^ (crc >> 8)


def payload(msg, values):
    _, _, fields, ext = msg
    out = b""
    for t, n, length in wire(fields) + ext:
        v = values.get(n, 0)
        if t == "char":
            out += v.encode().ljust(length, b"\0")[:length]
        else:
            out += struct.pack("<" + PACK[t], v)
    return out.rstrip(b"\0") or b"\0"  # MAVLink 2 truncates trailing zeros, keeps one byte


def packet(msg, values, seq, sysid=1, compid=25):
    body = payload(msg, values)
    header = struct.pack("<BBBBBB", len(body), 0, 0, seq, sysid, compid) + struct.pack("<I", msg[0])[:3]
    crc = x25(bytes([crc_extra(msg)]), x25(header + body))
    return b"\xFD" + header + body + struct.pack("<H", crc)


def c_string(b):
    return '"' + "".join("\\x%02X" % x for x in b) + '"'


if __name__ == "__main__":
    for m in (HEARTBEAT, SCALED_PRESSURE, NAMED_VALUE_FLOAT, TVAC_PAYLOAD):
        print("CRC_EXTRA", m[1], crc_extra(m))
    beat = {"type": 18, "autopilot": 8, "system_status": 4, "mavlink_version": 3}
    # builtin:mavlink: a heartbeat, then TVAC_PAYLOAD.
    stream = packet(HEARTBEAT, beat, 0) + packet(
        TVAC_PAYLOAD, {"time_boot_ms": 4168000, "seq": 1042, "t0": 31.25, "t1": 4.875,
                       "t2": 2.1875, "t3": -12.625, "heater_w": 1.5, "status": 0x20}, 1)
    print("mavlink", len(stream), c_string(stream))
    # builtin:mavlink-named: a heartbeat, T0, the barometer, T2, T3, HEATER (completes the frame).
    t = 4168000
    named = packet(HEARTBEAT, beat, 0)
    named += packet(NAMED_VALUE_FLOAT, {"time_boot_ms": t, "name": "T0", "value": 31.25}, 1)
    named += packet(SCALED_PRESSURE, {"time_boot_ms": t, "temperature": 488}, 2)
    named += packet(NAMED_VALUE_FLOAT, {"time_boot_ms": t, "name": "T2", "value": 2.1875}, 3)
    named += packet(NAMED_VALUE_FLOAT, {"time_boot_ms": t, "name": "T3", "value": -12.625}, 4)
    named += packet(NAMED_VALUE_FLOAT, {"time_boot_ms": t, "name": "HEATER", "value": 1.5}, 5)
    print("mavlink-named", len(named), c_string(named))
    # A signed TVAC_PAYLOAD (incompat_flags 0x01, 13 signature bytes the bench skips) and an
    # ATTITUDE (30, CRC_EXTRA 39) the format does not read.
    ATTITUDE = (30, "ATTITUDE", [("uint32_t", "time_boot_ms", 0), ("float", "roll", 0),
                ("float", "pitch", 0), ("float", "yaw", 0), ("float", "rollspeed", 0),
                ("float", "pitchspeed", 0), ("float", "yawspeed", 0)], [])
    print("CRC_EXTRA ATTITUDE", crc_extra(ATTITUDE))
    print("attitude", c_string(packet(ATTITUDE, {"time_boot_ms": t, "roll": 0.1}, 6)))
    body = payload(TVAC_PAYLOAD, {"time_boot_ms": t + 1000, "seq": 1043, "t0": 31.0})
    header = struct.pack("<BBBBBB", len(body), 0x01, 0, 7, 1, 25) + struct.pack("<I", 54300)[:3]
    crc = x25(bytes([crc_extra(TVAC_PAYLOAD)]), x25(header + body))
    signed = b"\xFD" + header + body + struct.pack("<H", crc) + bytes(range(1, 14))
    print("signed", c_string(signed))

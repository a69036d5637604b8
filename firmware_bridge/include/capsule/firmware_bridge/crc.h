// CRC-16/MCRF4XX, the checksum of every MAVLink frame (the spec calls it X.25).
//
// Polynomial 0x1021 (reflected), initial value 0xFFFF, no final XOR. Byte-wise
// update, as in the MAVLink specification ("Checksum"):
//   tmp = b ^ (crc & 0xFF);  tmp ^= (tmp << 4) & 0xFF;
//   crc = (crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)
// The frame checksum covers the frame from the length byte to the end of the payload,
// then the message's CRC_EXTRA byte (message_definition.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace capsule::firmware_bridge {

constexpr uint16_t kCrcInit = 0xFFFF;

constexpr uint16_t CrcAccumulate(uint8_t byte, uint16_t crc) {
  uint8_t tmp = static_cast<uint8_t>(byte ^ static_cast<uint8_t>(crc & 0xFF));
  tmp = static_cast<uint8_t>(tmp ^ static_cast<uint8_t>(tmp << 4));
  return static_cast<uint16_t>((crc >> 8) ^ (static_cast<uint16_t>(tmp) << 8) ^
                               (static_cast<uint16_t>(tmp) << 3) ^ (tmp >> 4));
}

inline uint16_t CrcAccumulate(const uint8_t* data, size_t length, uint16_t crc) {
  for (size_t i = 0; i < length; ++i) crc = CrcAccumulate(data[i], crc);
  return crc;
}

inline uint16_t CrcAccumulate(std::string_view text, uint16_t crc) {
  for (char c : text) crc = CrcAccumulate(static_cast<uint8_t>(c), crc);
  return crc;
}

}  // namespace capsule::firmware_bridge

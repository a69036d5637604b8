// MAVLink 2 message signing (MAVLink "Message Signing").
//
// A signed frame has incompatibility flag 0x01 and 13 more bytes after the checksum:
//   link_id (1), timestamp (6, little-endian, units of 10 us since 2015-01-01 UTC),
//   signature (6) = first 6 bytes of SHA-256(key(32) | header | payload | crc | link_id | timestamp).
// SHA-256 comes from OpenSSL's libcrypto. A receiver keeps, per stream
// (system id, component id, link id), the last timestamp it accepted and refuses a
// frame whose timestamp is not newer (a replay); a new stream is accepted when its
// timestamp is at most 60 s older than the receiver's clock.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>

namespace capsule::firmware_bridge {

using SigningKey = std::array<uint8_t, 32>;

// Key from a passphrase the way ground stations derive it: SHA-256 of the text.
SigningKey KeyFromPassphrase(const std::string& passphrase);

// Reads a key file: 64 hexadecimal digits (the 32 key bytes), or else any other
// non-empty text, taken as a passphrase (surrounding whitespace removed). Throws
// std::runtime_error naming the file when it cannot be read or is empty.
SigningKey ReadSigningKeyFile(const std::string& path);

// Now in signing units: 10 us since 2015-01-01 00:00:00 UTC.
uint64_t SigningTimestampNow();
constexpr uint64_t kSigningUnitsPerSecond = 100000;

// The 6-byte signature of `frame` (magic byte to checksum, `length` bytes) with its
// link id and timestamp.
std::array<uint8_t, 6> ComputeSignature(const SigningKey& key, const uint8_t* frame,
                                        size_t length, uint8_t link_id, uint64_t timestamp);

// Sending side: a key, a link id and strictly increasing timestamps.
class Signer {
 public:
  Signer(const SigningKey& key, uint8_t link_id) : key_(key), link_id_(link_id) {}
  const SigningKey& key() const { return key_; }
  uint8_t link_id() const { return link_id_; }
  uint64_t NextTimestamp();  // max(now, last + 1)

 private:
  SigningKey key_;
  uint8_t link_id_;
  uint64_t last_timestamp_ = 0;
};

enum class SignatureCheck { kAccepted, kUnsigned, kBadSignature, kReplayed };
const char* ToString(SignatureCheck check);

// Receiving side: checks signatures and the replay window.
class SignatureVerifier {
 public:
  explicit SignatureVerifier(const SigningKey& key) : key_(key) {}
  // `frame` is a whole v2 frame of `length` bytes as received.
  SignatureCheck Check(const uint8_t* frame, size_t length);

 private:
  SigningKey key_;
  std::map<std::tuple<uint8_t, uint8_t, uint8_t>, uint64_t> last_timestamp_;
};

}  // namespace capsule::firmware_bridge

// MAVLink framing: encoding frames (v2, and v1 for old peers) and a streaming parser.
//
// v2 frame (MAVLink "Packet Serialization"):
//   0xFD | len | incompat_flags | compat_flags | seq | sysid | compid | msgid (3, LE)
//   | payload (len) | checksum (2, LE) | [signature block, 13 bytes, if incompat & 0x01]
// v1 frame: 0xFE | len | seq | sysid | compid | msgid (1) | payload | checksum.
// checksum = X.25 over everything after the magic byte up to the payload's end, then
// the message's CRC_EXTRA (crc.h, message_definition.h).
//
// The parser takes bytes in any chunking, and after garbage or a bad checksum moves on
// by one byte and looks for the next start marker (resynchronisation). It drops frames
// with an incompatibility flag other than "signed", checks signatures when given a
// verifier, counts sequence gaps per source (system, component), and passes frames of
// unknown messages through intact (their raw bytes are kept; as their checksum cannot
// be checked without CRC_EXTRA, such a frame is accepted only when a start marker
// follows it or it ends at a boundary the transport marked, such as the end of a UDP
// datagram).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "capsule/firmware_bridge/crc.h"
#include "capsule/firmware_bridge/messages.h"
#include "capsule/firmware_bridge/signing.h"

namespace capsule::firmware_bridge {

constexpr uint8_t kMagicV1 = 0xFE;
constexpr uint8_t kMagicV2 = 0xFD;
constexpr uint8_t kIncompatSigned = 0x01;
constexpr size_t kHeaderLengthV2 = 10;
constexpr size_t kHeaderLengthV1 = 6;
constexpr size_t kSignatureLength = 13;
constexpr size_t kMaxFrameLength = kHeaderLengthV2 + 255 + 2 + kSignatureLength;

// One received (or encoded) frame, with its raw bytes.
struct Frame {
  uint8_t version = 2;
  uint8_t incompat_flags = 0;
  uint8_t compat_flags = 0;
  uint8_t seq = 0;
  uint8_t system_id = 0;
  uint8_t component_id = 0;
  uint32_t message_id = 0;
  uint8_t payload_length = 0;
  bool known = false;  // a message of capsule's table; its checksum was verified
  std::array<uint8_t, kMaxFrameLength> raw{};
  uint16_t raw_length = 0;

  size_t header_length() const { return version == 2 ? kHeaderLengthV2 : kHeaderLengthV1; }
  const uint8_t* payload() const { return raw.data() + header_length(); }
  bool is_signed() const { return version == 2 && (incompat_flags & kIncompatSigned) != 0; }
  uint8_t link_id() const;            // 0 when unsigned
  uint64_t signing_timestamp() const; // 0 when unsigned
};

// Decodes the frame's payload as message M; nullopt when it holds another message.
template <class M> std::optional<M> Decode(const Frame& frame) {
  if (frame.message_id != M::kId) return std::nullopt;
  return UnpackPayload<M>(frame.payload(), frame.payload_length);
}

// Encodes messages of one source (system id, component id), numbering them.
class Encoder {
 public:
  Encoder(uint8_t system_id, uint8_t component_id)
      : system_id_(system_id), component_id_(component_id) {}
  void EnableSigning(const SigningKey& key, uint8_t link_id) { signer_.emplace(key, link_id); }
  bool signing() const { return signer_.has_value(); }
  uint8_t system_id() const { return system_id_; }
  uint8_t component_id() const { return component_id_; }

  // Writes one v2 frame of m into out (kMaxFrameLength bytes) and returns its length.
  template <class M> size_t Encode(const M& m, uint8_t* out) {
    uint8_t payload[255];
    const uint8_t length = PackPayload(m, payload);
    return EncodeRaw(M::kId, InfoOf<M>().crc_extra, payload, length, out);
  }
  template <class M> std::vector<uint8_t> Encode(const M& m) {
    std::vector<uint8_t> out(kMaxFrameLength);
    out.resize(Encode(m, out.data()));
    return out;
  }
  // A v1 frame (no truncation, no signing, message id below 256).
  template <class M> std::vector<uint8_t> EncodeV1(const M& m) {
    static_assert(M::kId < 256, "MAVLink 1 carries message ids below 256");
    uint8_t payload[255];
    PackPayload(m, payload);
    return EncodeRawV1(static_cast<uint8_t>(M::kId), InfoOf<M>().crc_extra, payload,
                       InfoOf<M>().min_length);
  }
  // Any message from its payload bytes (an unknown message's, for instance).
  size_t EncodeRaw(uint32_t message_id, uint8_t crc_extra, const uint8_t* payload,
                   uint8_t length, uint8_t* out);
  std::vector<uint8_t> EncodeRawV1(uint8_t message_id, uint8_t crc_extra,
                                   const uint8_t* payload, uint8_t length);

 private:
  uint8_t system_id_;
  uint8_t component_id_;
  uint8_t seq_ = 0;
  std::optional<Signer> signer_;
};

struct ParserStats {
  uint64_t frames = 0;              // accepted frames
  uint64_t unknown_messages = 0;    // accepted frames of messages not in the table
  uint64_t bytes = 0;               // bytes fed
  uint64_t skipped_bytes = 0;       // bytes dropped while looking for a start marker
  uint64_t crc_errors = 0;
  uint64_t unsupported_flags = 0;   // frames dropped for an unknown incompatibility flag
  uint64_t unsigned_rejected = 0;   // with a verifier: frames without a signature
  uint64_t bad_signatures = 0;
  uint64_t replays = 0;
  uint64_t lost = 0;                // sequence numbers skipped, over all sources
  uint64_t duplicates = 0;          // a sequence number seen twice in a row
  uint64_t reordered = 0;           // a sequence number older than the last one
  std::string Summary() const;
};

class Parser {
 public:
  // With a verifier, only frames with a valid, fresh signature are accepted.
  void SetVerifier(SignatureVerifier* verifier) { verifier_ = verifier; }
  // Appends received bytes.
  void Push(const uint8_t* data, size_t length);
  // Marks the end of the bytes pushed so far as a frame boundary (end of a datagram).
  void MarkBoundary();
  // Takes the next complete frame out of the bytes pushed so far.
  bool Next(Frame* frame);
  const ParserStats& stats() const { return stats_; }
  size_t buffered() const { return buffer_.size() - start_; }

 private:
  void TrackSequence(const Frame& frame);

  bool AtBoundary(size_t position) const;

  std::vector<uint8_t> buffer_;
  size_t start_ = 0;
  std::vector<size_t> boundaries_;  // positions in buffer_
  SignatureVerifier* verifier_ = nullptr;
  ParserStats stats_;
  std::unordered_map<uint16_t, uint8_t> last_seq_;  // key: sysid << 8 | compid
};

}  // namespace capsule::firmware_bridge

// libFuzzer target of the MAVLink parser (CAPSULE_BUILD_FUZZERS=ON, clang):
//   build-bridge-fuzz/tests/firmware_bridge/firmware_bridge_fuzz_parser
//       NEW_CORPUS_DIR tests/firmware_bridge/fuzz_corpus -max_total_time=300
// The first input byte chooses the chunk size the bytes are fed in and whether a
// signature verifier is set; every accepted frame of a known message is decoded,
// encoded again and parsed again, which must give back the same message id and payload.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "capsule/firmware_bridge/codec.h"

namespace fb = capsule::firmware_bridge;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const size_t chunk = 1 + (data[0] & 0x3F);
  const bool verify = (data[0] & 0x40) != 0;
  static const fb::SigningKey key = fb::KeyFromPassphrase("fuzz");
  fb::SignatureVerifier verifier(key);
  fb::Parser parser;
  if (verify) parser.SetVerifier(&verifier);
  fb::Frame f;
  for (size_t pos = 1; pos < size; pos += chunk) {
    const size_t n = pos + chunk <= size ? chunk : size - pos;
    parser.Push(data + pos, n);
    if (data[0] & 0x80) parser.MarkBoundary();
    while (parser.Next(&f)) {
      if (f.raw_length > fb::kMaxFrameLength ||
          f.raw_length != f.header_length() + f.payload_length + 2 + (f.is_signed() ? 13 : 0)) {
        std::abort();
      }
      fb::ForEachMessageType([&](auto tag) {
        using M = decltype(tag);
        if (f.message_id != M::kId) return;
        const M m = *fb::Decode<M>(f);
        fb::Encoder enc(f.system_id, f.component_id);
        uint8_t out[fb::kMaxFrameLength];
        const size_t len = enc.Encode(m, out);
        fb::Parser again;
        again.Push(out, len);
        fb::Frame g;
        if (!again.Next(&g) || g.message_id != M::kId) std::abort();
        // Same fields: the re-encoded payload equals the original, zero-filled and
        // cut to the message's length, then truncated.
        uint8_t a[255] = {}, b[255] = {};
        const size_t max = fb::InfoOf<M>().max_length;
        std::memcpy(a, f.payload(), f.payload_length < max ? f.payload_length : max);
        std::memcpy(b, g.payload(), g.payload_length);
        if (std::memcmp(a, b, max) != 0) std::abort();
      });
    }
  }
  return 0;
}

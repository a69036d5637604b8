// Helper of the node-mavlink interoperability test (node/interop.js):
//   interop_tool encode [PASSPHRASE]  prints one JSON object a line: a sample of every
//                                     message, "full" (no truncation) and "sparse"
//                                     (truncated), with its fields and frame bytes (hex),
//                                     signed with SHA-256(PASSPHRASE) when given;
//   interop_tool decode [PASSPHRASE]  reads frames as hex lines on stdin and prints each
//                                     accepted frame as JSON (signature required when
//                                     a passphrase is given), then a line of statistics.
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "capsule/firmware_bridge/codec.h"

namespace fb = capsule::firmware_bridge;

namespace {

struct ToJson {
  nlohmann::json* out;
  template <class T> void operator()(const char* name, const T& v) {
    if constexpr (std::is_same_v<T, std::array<char, 50>>) {
      size_t n = 0;
      while (n < v.size() && v[n] != 0) ++n;
      (*out)[name] = std::string(v.data(), n);
    } else if constexpr (std::is_same_v<T, int64_t> || std::is_same_v<T, uint64_t>) {
      (*out)[name] = std::to_string(v);  // exact in JavaScript as a BigInt
    } else if constexpr (std::is_same_v<T, float>) {
      (*out)[name] = static_cast<double>(v);
    } else {
      (*out)[name] = v;
    }
  }
  void Extensions() {}
};

// Fills field i with a non-zero value, or (sparse) only the field at offset 0.
struct Fill {
  const fb::MessageInfo* info;
  bool sparse;
  size_t index = 0;
  template <class T> void operator()(const char*, T& v) {
    const size_t i = index++;
    const bool set = !sparse || info->offsets[i] == 0;
    if constexpr (std::is_same_v<T, std::array<char, 50>>) {
      v.fill(0);
      if (set) {
        const std::string t = sparse ? "x" : "capsule interop " + std::to_string(i) + " 0123456789012345678901234567";
        std::copy_n(t.begin(), std::min<size_t>(t.size(), 50), v.begin());
      }
    } else if constexpr (fb::detail::FieldTraits<T>::kLength > 0) {
      for (size_t k = 0; k < v.size(); ++k) {
        v[k] = set ? static_cast<typename T::value_type>(1.5f * (i + k + 1) - 0.375f) : 0;
      }
    } else if constexpr (std::is_floating_point_v<T>) {
      v = set ? static_cast<T>(-2.71828 * (i + 1)) : 0;
    } else if constexpr (sizeof(T) == 8) {
      v = set ? static_cast<T>(0x0102030405060708ULL * (i + 1)) : 0;
    } else {
      v = set ? static_cast<T>(37 * i + 11) : 0;
    }
  }
  void Extensions() {}
};

std::string Hex(const uint8_t* d, size_t n) {
  static const char* k = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < n; ++i) {
    s += k[d[i] >> 4];
    s += k[d[i] & 15];
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: interop_tool encode|decode [PASSPHRASE]\n";
    return 2;
  }
  const std::string mode = argv[1];
  const bool sign = argc > 2;
  const fb::SigningKey key = fb::KeyFromPassphrase(sign ? argv[2] : "");
  if (mode == "encode") {
    fb::Encoder enc(42, 17);
    if (sign) enc.EnableSigning(key, 7);
    int seq = 0;
    fb::ForEachMessageType([&](auto tag) {
      using M = decltype(tag);
      for (bool sparse : {false, true}) {
        M m;
        Fill fill{&fb::InfoOf<M>(), sparse};
        M::Fields(m, fill);
        uint8_t buf[fb::kMaxFrameLength];
        const size_t n = enc.Encode(m, buf);
        nlohmann::json j;
        j["name"] = M::kName;
        j["id"] = M::kId;
        j["sparse"] = sparse;
        j["seq"] = seq++ & 0xFF;
        j["payload_length"] = buf[1];
        ToJson tj{&j["fields"]};
        M::Fields(m, tj);
        j["hex"] = Hex(buf, n);
        std::cout << j.dump() << "\n";
      }
    });
    return 0;
  }
  if (mode == "decode") {
    fb::Parser parser;
    fb::SignatureVerifier verifier(key);
    if (sign) parser.SetVerifier(&verifier);
    std::string line;
    fb::Frame f;
    while (std::getline(std::cin, line)) {
      std::vector<uint8_t> bytes;
      for (size_t i = 0; i + 1 < line.size(); i += 2) {
        bytes.push_back(static_cast<uint8_t>(std::stoi(line.substr(i, 2), nullptr, 16)));
      }
      parser.Push(bytes.data(), bytes.size());
      while (parser.Next(&f)) {
        nlohmann::json j;
        j["id"] = f.message_id;
        j["signed"] = f.is_signed();
        j["payload_length"] = f.payload_length;
        fb::ForEachMessageType([&](auto tag) {
          using M = decltype(tag);
          if (f.message_id != M::kId) return;
          const M m = *fb::Decode<M>(f);
          j["name"] = M::kName;
          ToJson tj{&j["fields"]};
          M::Fields(m, tj);
        });
        std::cout << j.dump() << "\n";
      }
    }
    std::cout << nlohmann::json{{"stats", parser.stats().Summary()},
                                {"crc_errors", parser.stats().crc_errors},
                                {"bad_signatures", parser.stats().bad_signatures},
                                {"replays", parser.stats().replays}}.dump()
              << "\n";
    return 0;
  }
  std::cerr << "interop_tool: unknown mode '" << mode << "'\n";
  return 2;
}

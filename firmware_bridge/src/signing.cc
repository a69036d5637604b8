#include "capsule/firmware_bridge/signing.h"

#include <openssl/evp.h>

#include <cctype>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "capsule/formats/enum_names.h"

namespace capsule::firmware_bridge {
namespace {

constexpr uint64_t kUnixSecondsAt2015 = 1420070400;
constexpr uint64_t kNewStreamWindow = 60 * kSigningUnitsPerSecond;

void Sha256(const uint8_t* a, size_t na, const uint8_t* b, size_t nb, const uint8_t* c,
            size_t nc, uint8_t out[32]) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  if (ctx == nullptr) throw std::runtime_error("OpenSSL: EVP_MD_CTX_new failed");
  unsigned int n = 0;
  bool ok = EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) == 1 &&
            EVP_DigestUpdate(ctx, a, na) == 1 && (nb == 0 || EVP_DigestUpdate(ctx, b, nb) == 1) &&
            (nc == 0 || EVP_DigestUpdate(ctx, c, nc) == 1) && EVP_DigestFinal_ex(ctx, out, &n) == 1;
  EVP_MD_CTX_free(ctx);
  if (!ok || n != 32) throw std::runtime_error("OpenSSL: SHA-256 failed");
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

SigningKey KeyFromPassphrase(const std::string& passphrase) {
  SigningKey key{};
  Sha256(reinterpret_cast<const uint8_t*>(passphrase.data()), passphrase.size(), nullptr, 0,
         nullptr, 0, key.data());
  return key;
}

SigningKey ReadSigningKeyFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("signing key file '" + path + "': cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  size_t b = 0, e = text.size();
  while (b < e && std::isspace(static_cast<unsigned char>(text[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(text[e - 1]))) --e;
  text = text.substr(b, e - b);
  if (text.empty()) throw std::runtime_error("signing key file '" + path + "': is empty");
  bool hex = text.size() == 64;
  for (char c : text) hex = hex && HexValue(c) >= 0;
  if (!hex) return KeyFromPassphrase(text);
  SigningKey key{};
  for (size_t i = 0; i < 32; ++i) {
    key[i] = static_cast<uint8_t>(HexValue(text[2 * i]) * 16 + HexValue(text[2 * i + 1]));
  }
  return key;
}

uint64_t SigningTimestampNow() {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  return static_cast<uint64_t>(us) / 10 - kUnixSecondsAt2015 * kSigningUnitsPerSecond;
}

std::array<uint8_t, 6> ComputeSignature(const SigningKey& key, const uint8_t* frame,
                                        size_t length, uint8_t link_id, uint64_t timestamp) {
  uint8_t tail[7];
  tail[0] = link_id;
  for (int i = 0; i < 6; ++i) tail[1 + i] = static_cast<uint8_t>(timestamp >> (8 * i));
  uint8_t digest[32];
  Sha256(key.data(), key.size(), frame, length, tail, sizeof(tail), digest);
  std::array<uint8_t, 6> sig;
  std::memcpy(sig.data(), digest, 6);
  return sig;
}

uint64_t Signer::NextTimestamp() {
  const uint64_t now = SigningTimestampNow();
  last_timestamp_ = now > last_timestamp_ ? now : last_timestamp_ + 1;
  return last_timestamp_;
}

constexpr formats::EnumNames<SignatureCheck, 4> kSignatureCheckNames{{
    {SignatureCheck::kAccepted, "accepted"}, {SignatureCheck::kUnsigned, "unsigned"},
    {SignatureCheck::kBadSignature, "bad signature"}, {SignatureCheck::kReplayed, "replayed or stale timestamp"}}};

const char* ToString(SignatureCheck check) { return formats::NameOf(kSignatureCheckNames, check, "unknown"); }

SignatureCheck SignatureVerifier::Check(const uint8_t* frame, size_t length) {
  if (length < 10 + 2 + 13 || frame[0] != 0xFD || (frame[2] & 0x01) == 0) {
    return SignatureCheck::kUnsigned;
  }
  const size_t signed_part = length - 13;
  const uint8_t* block = frame + signed_part;
  const uint8_t link_id = block[0];
  uint64_t timestamp = 0;
  for (int i = 0; i < 6; ++i) timestamp |= static_cast<uint64_t>(block[1 + i]) << (8 * i);
  const auto expected = ComputeSignature(key_, frame, signed_part, link_id, timestamp);
  if (std::memcmp(expected.data(), block + 7, 6) != 0) return SignatureCheck::kBadSignature;
  const auto stream = std::make_tuple(frame[5], frame[6], link_id);
  auto it = last_timestamp_.find(stream);
  if (it == last_timestamp_.end()) {
    const uint64_t now = SigningTimestampNow();
    if (timestamp + kNewStreamWindow < now) return SignatureCheck::kReplayed;
    last_timestamp_.emplace(stream, timestamp);
  } else {
    if (timestamp <= it->second) return SignatureCheck::kReplayed;
    it->second = timestamp;
  }
  return SignatureCheck::kAccepted;
}

}  // namespace capsule::firmware_bridge

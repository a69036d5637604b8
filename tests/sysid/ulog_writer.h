// A minimal ULog writer for tests: builds files byte by byte as the specification lays
// them out, so the reader can be checked against files whose every value is known.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace capsule::sysid::testing {

class UlogWriter {
 public:
  // version 1 writes a flag bits message; version 0 does not.
  explicit UlogWriter(std::uint8_t version = 1, std::uint64_t start_us = 1000000) {
    const std::uint8_t magic[7] = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35};
    bytes_.assign(magic, magic + 7);
    bytes_.push_back(version);
    Put(start_us);
    if (version >= 1) FlagBits(0, 0, {});
  }

  // Rewrites the flag bits message (always the first one).
  void FlagBits(std::uint8_t compat0, std::uint8_t incompat0, std::vector<std::uint64_t> offsets,
                std::uint8_t incompat_other = 0) {
    std::vector<std::uint8_t> p(40, 0);
    p[0] = compat0;
    p[8] = incompat0;
    p[9] = incompat_other;
    for (std::size_t i = 0; i < offsets.size() && i < 3; ++i) std::memcpy(&p[16 + 8 * i], &offsets[i], 8);
    if (bytes_.size() == 16) {
      Message('B', p);
    } else {
      std::memcpy(&bytes_[16 + 3], p.data(), 40);
    }
  }

  void Format(const std::string& text) { Message('F', Str(text)); }
  void Info(const std::string& key, const std::vector<std::uint8_t>& value) {
    std::vector<std::uint8_t> p{static_cast<std::uint8_t>(key.size())};
    Append(p, key);
    Append(p, value);
    Message('I', p);
  }
  void InfoString(const std::string& name, const std::string& value) {
    Info("char[" + std::to_string(value.size()) + "] " + name, Str(value));
  }
  void MultiInfo(const std::string& key, const std::string& value, bool continued) {
    std::vector<std::uint8_t> p{static_cast<std::uint8_t>(continued ? 1 : 0),
                                static_cast<std::uint8_t>(key.size())};
    Append(p, key);
    Append(p, value);
    Message('M', p);
  }
  void ParamFloat(const std::string& name, float v) { Param('P', "float " + name, &v, 0xff); }
  void ParamInt(const std::string& name, std::int32_t v) { Param('P', "int32_t " + name, &v, 0xff); }
  void DefaultParamFloat(const std::string& name, float v, std::uint8_t bits) {
    Param('Q', "float " + name, &v, bits);
  }
  void Subscribe(std::uint8_t multi_id, std::uint16_t msg_id, const std::string& name) {
    std::vector<std::uint8_t> p{multi_id};
    PutTo(p, msg_id);
    Append(p, name);
    Message('A', p);
  }
  // Format(f) for each of `formats`, then Subscribe(0, i, topic) to the i-th one's topic
  // (its text before ':'), in that order.
  void FormatAndSubscribe(const std::vector<std::string>& formats) {
    for (const std::string& f : formats) Format(f);
    for (std::size_t i = 0; i < formats.size(); ++i) {
      Subscribe(0, static_cast<std::uint16_t>(i), formats[i].substr(0, formats[i].find(':')));
    }
  }
  void Unsubscribe(std::uint16_t msg_id) {
    std::vector<std::uint8_t> p;
    PutTo(p, msg_id);
    Message('R', p);
  }
  void Data(std::uint16_t msg_id, const std::vector<std::uint8_t>& data) {
    std::vector<std::uint8_t> p;
    PutTo(p, msg_id);
    Append(p, data);
    Message('D', p);
  }
  void Log(std::uint8_t level, std::uint64_t t_us, const std::string& text) {
    std::vector<std::uint8_t> p{level};
    PutTo(p, t_us);
    Append(p, text);
    Message('L', p);
  }
  void LogTagged(std::uint8_t level, std::uint16_t tag, std::uint64_t t_us, const std::string& text) {
    std::vector<std::uint8_t> p{level};
    PutTo(p, tag);
    PutTo(p, t_us);
    Append(p, text);
    Message('C', p);
  }
  void Sync() { Message('S', {0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12}); }
  void Dropout(std::uint16_t ms) {
    std::vector<std::uint8_t> p;
    PutTo(p, ms);
    Message('O', p);
  }
  void Message(char type, const std::vector<std::uint8_t>& payload) {
    PutTo(bytes_, static_cast<std::uint16_t>(payload.size()));
    bytes_.push_back(static_cast<std::uint8_t>(type));
    Append(bytes_, payload);
  }
  void Raw(const std::vector<std::uint8_t>& b) { Append(bytes_, b); }

  std::vector<std::uint8_t>& bytes() { return bytes_; }

  template <typename T>
  static void PutTo(std::vector<std::uint8_t>& out, T v) {
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out.insert(out.end(), b, b + sizeof(T));
  }
  static std::vector<std::uint8_t> Str(const std::string& s) { return {s.begin(), s.end()}; }
  static void Append(std::vector<std::uint8_t>& out, const std::vector<std::uint8_t>& b) {
    out.insert(out.end(), b.begin(), b.end());
  }
  // A string's bytes straight from the string: a temporary vector of them (Str) only to
  // append it is an allocation freed at once, and GCC 12 at -O3 then warns
  // (-Wfree-nonheap-object) that the inlined vector frees a pointer it did not allocate.
  static void Append(std::vector<std::uint8_t>& out, const std::string& s) { out.insert(out.end(), s.begin(), s.end()); }

 private:
  template <typename T>
  void Put(T v) { PutTo(bytes_, v); }
  void Param(char type, const std::string& key, const void* v, std::uint8_t bits) {
    std::vector<std::uint8_t> p;
    if (type == 'Q') p.push_back(bits);
    p.push_back(static_cast<std::uint8_t>(key.size()));
    Append(p, key);
    const auto* b = static_cast<const std::uint8_t*>(v);
    p.insert(p.end(), b, b + 4);
    Message(type, p);
  }

  std::vector<std::uint8_t> bytes_;
};

// Packs the values of one sample in order.
class Packer {
 public:
  template <typename T>
  Packer& Add(T v) {
    UlogWriter::PutTo(bytes_, v);
    return *this;
  }
  Packer& Zeros(std::size_t n) {
    bytes_.insert(bytes_.end(), n, 0);
    return *this;
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

}  // namespace capsule::sysid::testing

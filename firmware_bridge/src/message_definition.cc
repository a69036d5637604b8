#include "capsule/firmware_bridge/message_definition.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>

#include "capsule/firmware_bridge/crc.h"
#include "capsule/formats/enum_names.h"

namespace capsule::firmware_bridge {
namespace {

size_t FieldBytes(const FieldDefinition& f) {
  return FieldTypeSize(f.type) * (f.array_length == 0 ? 1 : f.array_length);
}

// Indices of `fields` in wire order: base fields stably sorted by element size
// (largest first), then extensions in definition order.
std::vector<size_t> WireOrder(const std::vector<FieldDefinition>& fields) {
  std::vector<size_t> base, ext;
  for (size_t i = 0; i < fields.size(); ++i) (fields[i].extension ? ext : base).push_back(i);
  std::stable_sort(base.begin(), base.end(), [&](size_t a, size_t b) {
    return FieldTypeSize(fields[a].type) > FieldTypeSize(fields[b].type);
  });
  base.insert(base.end(), ext.begin(), ext.end());
  return base;
}

}  // namespace

size_t FieldTypeSize(FieldType type) {
  switch (type) {
    case FieldType::kUint8: case FieldType::kInt8: case FieldType::kChar: return 1;
    case FieldType::kUint16: case FieldType::kInt16: return 2;
    case FieldType::kUint32: case FieldType::kInt32: case FieldType::kFloat: return 4;
    case FieldType::kUint64: case FieldType::kInt64: case FieldType::kDouble: return 8;
  }
  throw std::logic_error("FieldTypeSize: unknown field type");
}

constexpr formats::EnumNames<FieldType, 11> kFieldTypeNames{{
    {FieldType::kUint8, "uint8_t"}, {FieldType::kInt8, "int8_t"}, {FieldType::kUint16, "uint16_t"},
    {FieldType::kInt16, "int16_t"}, {FieldType::kUint32, "uint32_t"}, {FieldType::kInt32, "int32_t"},
    {FieldType::kUint64, "uint64_t"}, {FieldType::kInt64, "int64_t"}, {FieldType::kFloat, "float"},
    {FieldType::kDouble, "double"}, {FieldType::kChar, "char"}}};

const char* FieldTypeName(FieldType type) {
  if (const char* name = formats::NameOf(kFieldTypeNames, type, nullptr)) return name;
  throw std::logic_error("FieldTypeName: unknown field type");
}

uint8_t ComputeCrcExtra(const std::string& name, const std::vector<FieldDefinition>& fields) {
  uint16_t crc = CrcAccumulate(name + " ", kCrcInit);
  for (size_t i : WireOrder(fields)) {
    const FieldDefinition& f = fields[i];
    if (f.extension) continue;
    crc = CrcAccumulate(std::string(FieldTypeName(f.type)) + " ", crc);
    crc = CrcAccumulate(f.name + " ", crc);
    if (f.array_length != 0) crc = CrcAccumulate(f.array_length, crc);
  }
  return static_cast<uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

MessageInfo MakeMessageInfo(uint32_t id, const std::string& name,
                            std::vector<FieldDefinition> fields) {
  MessageInfo info;
  info.id = id;
  info.name = name;
  info.offsets.assign(fields.size(), 0);
  size_t offset = 0, base_length = 0;
  for (size_t i : WireOrder(fields)) {
    info.offsets[i] = offset;
    offset += FieldBytes(fields[i]);
    if (!fields[i].extension) base_length = offset;
  }
  if (offset > 255) {
    throw std::invalid_argument("message " + name + ": payload of " + std::to_string(offset) +
                                " bytes exceeds 255");
  }
  info.min_length = static_cast<uint8_t>(base_length);
  info.max_length = static_cast<uint8_t>(offset);
  info.crc_extra = ComputeCrcExtra(name, fields);
  info.fields = std::move(fields);
  return info;
}

}  // namespace capsule::firmware_bridge

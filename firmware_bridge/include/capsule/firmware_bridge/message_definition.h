// Message definitions as data: the fields of a MAVLink message in the order of its XML
// definition (common.xml / minimal.xml), and what the specification derives from them.
//
// Wire layout (MAVLink "Serialization"): the base fields are sorted by the size of
// their element type, largest first, keeping the XML order among equal sizes (a stable
// sort); extension fields follow in XML order, unsorted. A payload is at most the sum
// of all field sizes (max_length) and at least the base fields' (min_length).
//
// CRC_EXTRA (MAVLink "CRC_EXTRA Calculation"): X.25 CRC over
//   name + ' ', then for each base field in wire order: type + ' ', name + ' ',
//   and for an array one byte holding its length;
//   crc_extra = (crc & 0xFF) ^ (crc >> 8).
// Extension fields do not enter it. The type is the C type of one element ("char"
// for strings, "uint8_t" for the special uint8_t_mavlink_version).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace capsule::firmware_bridge {

enum class FieldType : uint8_t {
  kUint8, kInt8, kUint16, kInt16, kUint32, kInt32, kUint64, kInt64, kFloat, kDouble, kChar
};

// Size of one element in bytes and its C type name as the XML spells it.
size_t FieldTypeSize(FieldType type);
const char* FieldTypeName(FieldType type);

struct FieldDefinition {
  std::string name;
  FieldType type = FieldType::kUint8;
  uint8_t array_length = 0;  // 0: a scalar; n: an array (or string) of n elements
  bool extension = false;    // declared after <extensions/>
};

// A message's definition and its derived layout. offsets[i] is the byte offset in the
// payload of fields[i] (fields stay in XML order).
struct MessageInfo {
  uint32_t id = 0;
  std::string name;
  std::vector<FieldDefinition> fields;
  std::vector<size_t> offsets;
  uint8_t crc_extra = 0;
  uint8_t min_length = 0;  // base fields only
  uint8_t max_length = 0;  // with extensions
};

// Computes offsets, CRC_EXTRA and lengths from `fields` (XML order). Throws
// std::invalid_argument if the payload would exceed 255 bytes.
MessageInfo MakeMessageInfo(uint32_t id, const std::string& name,
                            std::vector<FieldDefinition> fields);

// CRC_EXTRA alone, from the definition in XML order.
uint8_t ComputeCrcExtra(const std::string& name, const std::vector<FieldDefinition>& fields);

}  // namespace capsule::firmware_bridge

// The layout of a ROS1 message type, parsed from a connection's `message_definition`: the type's
// own .msg text followed by one section per dependency, each after a line of '=' and a line
// `MSG: pkg/Type`.
//
// Field lines are `TYPE NAME` where TYPE is a builtin (bool int8 uint8 int16 uint16 int32 uint32
// int64 uint64 float32 float64 string time duration; `byte` = int8 and `char` = uint8, as in
// ROS1), a message type by full name (`geometry_msgs/Vector3`) or by name relative to the
// section's package (`MotorState`), or `Header` (std_msgs/Header); with `[N]` (fixed array) or
// `[]` (variable array, uint32 length first). Constant lines `TYPE NAME=VALUE` and comments (`#`)
// are skipped. A definition that does not parse or does not resolve throws InputError
// (kBadDefinition) at its line and column.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace proprio::bag {

enum class Primitive : uint8_t {
  kBool, kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64, kFloat32, kFloat64,
  kString, kTime, kDuration,
  kMessage,  ///< not a primitive: a nested message type
};

/// Name as written in definitions ("uint8", "time", ...; "message" for kMessage).
std::string_view primitiveName(Primitive p);
/// Serialized size in bytes of a fixed-size primitive; 0 for string and message.
uint32_t primitiveSize(Primitive p);

enum class ArrayKind : uint8_t { kNone, kFixed, kVariable };

struct FieldSpec {
  std::string name;
  Primitive type = Primitive::kBool;
  int message = -1;                 ///< index into MessageSchema::types() when type == kMessage
  ArrayKind array = ArrayKind::kNone;
  uint32_t fixed_size = 0;          ///< N of T[N]
};

struct MessageSpec {
  std::string name;                 ///< full name, e.g. "sensor_msgs/Imu"
  std::vector<FieldSpec> fields;    ///< in serialization order
  uint64_t min_size = 0;            ///< fewest bytes a serialized value can take (empty arrays, strings)
  /// Index of the field `name`, or -1.
  int findField(std::string_view field) const;
};

class MessageSchema {
 public:
  /// Parses `definition` for the root type `type` (e.g. "sensor_msgs/Imu"). `source` names the
  /// definition in errors (e.g. "run.bag: connection 3 (/imu)"); the line and column are the
  /// definition's.
  static MessageSchema parse(std::string_view type, std::string_view definition, std::string source = {});

  const MessageSpec& root() const { return types_[0]; }
  /// The root first, then every type it uses, each once.
  const std::vector<MessageSpec>& types() const { return types_; }
  const MessageSpec& type(int index) const { return types_.at(static_cast<size_t>(index)); }

 private:
  std::vector<MessageSpec> types_;
};

}  // namespace proprio::bag

// A decoded ROS1 message as a generic value tree, driven by a MessageSchema, and field access by
// path.
//
// Serialization (ROS1, little-endian): fields in order; bool as one byte; time as uint32 sec,
// uint32 nsec; duration as int32 sec, int32 nsec; string as uint32 length and bytes; T[] as
// uint32 count and the elements; T[N] as N elements. Every read is bounds-checked: a message that
// ends early, an array or string length larger than the bytes left, or (by default) bytes left
// over throw InputError (kBadRecord, with the byte offset inside the message).
//
// Field paths: names separated by '.', each optionally indexed: `header.stamp`,
// `angular_velocity.x`, `position[3]`, `motorState[2].q`, `footForce[1]`, `pose.covariance[35]`.
// A time or duration also has `.sec` and `.nsec`. A path the type lacks, an index out of range or
// a leaf of the wrong kind throw InputError (kBadFieldPath) naming the path and the column.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "proprio/bag/message_schema.hpp"

namespace proprio::bag {

/// A time or duration value as serialized (duration seconds and nanoseconds may be negative).
struct Stamp {
  int64_t sec = 0;
  int64_t nsec = 0;
  double toSec() const { return static_cast<double>(sec) + 1e-9 * static_cast<double>(nsec); }
};

class Value {
 public:
  enum class Kind : uint8_t { kBool, kInt, kUInt, kFloat, kString, kTime, kDuration, kArray, kMessage };

  Value() = default;
  static Value boolean(bool b);
  static Value integer(Primitive type, int64_t v);
  static Value unsignedInteger(Primitive type, uint64_t v);
  static Value floating(Primitive type, double v);
  static Value string(std::string s);
  static Value stamp(Primitive type, Stamp s);  ///< type kTime or kDuration

  Kind kind() const { return kind_; }
  /// The field type this value was decoded from (kMessage for messages and arrays of messages).
  Primitive type() const { return type_; }
  bool isNumber() const;

  /// Numbers as double (bool 0/1; int64 and uint64 beyond 2^53 rounded), time and duration in
  /// seconds. Throws InputError (kBadFieldPath) for strings, arrays and messages.
  double toDouble() const;
  int64_t toInt() const;     ///< integers and bools exactly; throws otherwise
  uint64_t toUInt() const;   ///< unsigned integers and bools exactly; throws otherwise
  const std::string& str() const;  ///< strings; throws otherwise
  Stamp stampValue() const;        ///< time and duration; throws otherwise

  /// Elements of an array (0 for others).
  size_t size() const;
  /// Element i of an array (a copy; bounds-checked, throws InputError).
  Value element(size_t i) const;

  /// The message's type (messages only, else nullptr).
  const MessageSpec* spec() const { return spec_; }
  /// A message's fields in the spec's order, or an array's elements unless the array is packed
  /// (numbers are kept as their bytes: use element()).
  const std::vector<Value>& children() const { return items_; }
  bool packed() const { return packed_; }
  /// The field `name` of a message, or nullptr.
  const Value* field(std::string_view name) const;

  /// The value at `path` (a copy of the sub-tree), and its leaf as a number or a string.
  Value get(std::string_view path) const;
  double number(std::string_view path) const;
  std::string text(std::string_view path) const;

  /// Every leaf (number, string, time, duration) with its full path, in serialization order;
  /// `name#size` reports each array's length before its elements.
  void forEachLeaf(const std::function<void(const std::string& path, const Value& leaf)>& visit) const;

  // Building (the decoder).
  static Value message(const MessageSpec* spec, std::vector<Value> fields);
  static Value array(Primitive element_type, std::vector<Value> items);
  /// An array of fixed-size numbers kept as their serialized little-endian bytes.
  static Value packedArray(Primitive element_type, std::vector<uint8_t> bytes);

 private:
  struct Resolved;
  Resolved resolve(std::string_view path) const;

  Kind kind_ = Kind::kBool;
  Primitive type_ = Primitive::kBool;
  bool packed_ = false;
  union {
    bool b;
    int64_t i;
    uint64_t u;
    double d;
  } num_{};
  Stamp stamp_;
  std::string str_;
  std::vector<Value> items_;      ///< message fields, or array elements when not packed
  std::vector<uint8_t> packed_bytes_;
  const MessageSpec* spec_ = nullptr;
};

struct DecodeOptions {
  /// Accept bytes left over after the last field (otherwise InputError: the definition does not
  /// match the data).
  bool allow_trailing_bytes = false;
};

/// Decodes one serialized message of `schema`'s root type. `source` names the message in errors
/// (e.g. "run.bag: /imu message 12"). The schema must outlive the value (messages point to their
/// spec). Throws InputError (kBadRecord).
Value decodeMessage(const MessageSchema& schema, std::span<const uint8_t> bytes, const std::string& source = {},
                    const DecodeOptions& options = {});

}  // namespace proprio::bag

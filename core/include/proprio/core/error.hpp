// Errors for bad user input (files, configuration). Programmer errors are assertions instead.
//
// Every InputError names the file, the 1-based line and column (0 when the position does not
// apply, e.g. a missing file) and says what was expected. Binary files (ROS bags) have no lines:
// their errors give the byte offset as the line (0 beyond 2^31) and say "byte offset N" in the
// message. Libraries throw it; the CLI catches it,
// prints `file:line:column: error: message` and exits with code 2.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace proprio {

enum class ErrorKind {
  kIo,                  ///< file missing or unreadable, or not writable
  kEmptyFile,           ///< a file with no header or no data rows
  kBadNumber,           ///< a field that is not a number
  kNonFinite,           ///< NaN or inf where a finite number is required
  kTimeNotIncreasing,   ///< t going backwards or repeated
  kMissingColumn,       ///< a required column is absent from the header
  kUnknownColumn,       ///< a header column that the format or the robot does not know
  kDuplicateColumn,     ///< the same column twice in one header
  kFieldCount,          ///< a row with too few (truncated) or too many fields
  kMissingKey,          ///< a required YAML key is absent
  kBadValue,            ///< a YAML value of the wrong type or out of range
  kBadYaml,             ///< YAML that does not parse
  kUnsupportedVersion,  ///< a format version this build does not read
  kUnknownJoint,        ///< a joint column that the robot's URDF lacks
  kMissingJoint,        ///< a URDF joint without a column
  kBadRobot,            ///< a URDF or robot config that does not give a usable model
  kBadOption,           ///< an options struct that fails validation
  // Binary files (ROS bags): the position is the byte offset, given as the line (see below).
  kNotABag,                ///< a file without the ROS bag 2.0 magic
  kTruncated,              ///< a binary file that ends inside a record or before its index
  kBadRecord,              ///< a binary record or serialized message that does not decode
  kUnsupportedCompression, ///< a bag chunk compressed with a method this build does not read
  kBadDefinition,          ///< a ROS message definition that does not parse or resolve
  kBadFieldPath,           ///< a field path (e.g. `motorState[2].q`) that the message type lacks
};

/// Short stable name of an error kind, e.g. "bad-number" (used in messages and tests).
std::string_view errorKindName(ErrorKind kind);

class InputError : public std::runtime_error {
 public:
  InputError(ErrorKind kind, std::string file, int line, int column, const std::string& message);

  ErrorKind kind() const { return kind_; }
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  /// The bare message without the position prefix.
  const std::string& message() const { return message_; }

 private:
  ErrorKind kind_;
  std::string file_;
  int line_;
  int column_;
  std::string message_;
};

}  // namespace proprio

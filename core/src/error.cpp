#include "proprio/core/error.hpp"

namespace proprio {

std::string_view errorKindName(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kIo: return "io";
    case ErrorKind::kEmptyFile: return "empty-file";
    case ErrorKind::kBadNumber: return "bad-number";
    case ErrorKind::kNonFinite: return "non-finite";
    case ErrorKind::kTimeNotIncreasing: return "time-not-increasing";
    case ErrorKind::kMissingColumn: return "missing-column";
    case ErrorKind::kUnknownColumn: return "unknown-column";
    case ErrorKind::kDuplicateColumn: return "duplicate-column";
    case ErrorKind::kFieldCount: return "field-count";
    case ErrorKind::kMissingKey: return "missing-key";
    case ErrorKind::kBadValue: return "bad-value";
    case ErrorKind::kBadYaml: return "bad-yaml";
    case ErrorKind::kUnsupportedVersion: return "unsupported-version";
    case ErrorKind::kUnknownJoint: return "unknown-joint";
    case ErrorKind::kMissingJoint: return "missing-joint";
    case ErrorKind::kBadRobot: return "bad-robot";
    case ErrorKind::kBadOption: return "bad-option";
    case ErrorKind::kNotABag: return "not-a-bag";
    case ErrorKind::kTruncated: return "truncated";
    case ErrorKind::kBadRecord: return "bad-record";
    case ErrorKind::kUnsupportedCompression: return "unsupported-compression";
    case ErrorKind::kBadDefinition: return "bad-definition";
    case ErrorKind::kBadFieldPath: return "bad-field-path";
  }
  return "unknown";
}

namespace {
std::string formatPosition(const std::string& file, int line, int column, ErrorKind kind,
                           const std::string& message) {
  std::string out = file;
  if (line > 0) {
    out += ":" + std::to_string(line);
    if (column > 0) out += ":" + std::to_string(column);
  }
  out += ": error [";
  out += errorKindName(kind);
  out += "]: ";
  out += message;
  return out;
}
}  // namespace

InputError::InputError(ErrorKind kind, std::string file, int line, int column,
                       const std::string& message)
    : std::runtime_error(formatPosition(file, line, column, kind, message)),
      kind_(kind),
      file_(std::move(file)),
      line_(line),
      column_(column),
      message_(message) {}

}  // namespace proprio

#include "proprio/bag/message_value.hpp"

#include <bit>
#include <charconv>
#include <cstring>
#include <optional>

#include "proprio/core/error.hpp"

namespace proprio::bag {

static_assert(std::endian::native == std::endian::little, "the ROS1 decoder reads little-endian data in place");

namespace {

[[noreturn]] void pathError(std::string_view path, size_t column, const std::string& msg) {
  throw InputError(ErrorKind::kBadFieldPath, std::string(path), 1, static_cast<int>(column) + 1, msg);
}

[[noreturn]] void kindError(const char* want, Value::Kind kind) {
  static const char* names[] = {"bool", "integer", "unsigned integer", "float", "string",
                                "time", "duration", "array", "message"};
  throw InputError(ErrorKind::kBadFieldPath, "field value", 0, 0,
                   std::string("expected ") + want + ", the field holds a " + names[static_cast<int>(kind)]);
}

bool isPackable(Primitive p) {
  return p != Primitive::kString && p != Primitive::kTime && p != Primitive::kDuration && p != Primitive::kMessage;
}

template <typename T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// The value of one fixed-size number at `p`.
Value loadNumber(Primitive t, const uint8_t* p) {
  switch (t) {
    case Primitive::kBool: return Value::boolean(*p != 0);
    case Primitive::kInt8: return Value::integer(t, load<int8_t>(p));
    case Primitive::kUInt8: return Value::unsignedInteger(t, *p);
    case Primitive::kInt16: return Value::integer(t, load<int16_t>(p));
    case Primitive::kUInt16: return Value::unsignedInteger(t, load<uint16_t>(p));
    case Primitive::kInt32: return Value::integer(t, load<int32_t>(p));
    case Primitive::kUInt32: return Value::unsignedInteger(t, load<uint32_t>(p));
    case Primitive::kInt64: return Value::integer(t, load<int64_t>(p));
    case Primitive::kUInt64: return Value::unsignedInteger(t, load<uint64_t>(p));
    case Primitive::kFloat32: return Value::floating(t, static_cast<double>(load<float>(p)));
    case Primitive::kFloat64: return Value::floating(t, load<double>(p));
    case Primitive::kTime: return Value::stamp(t, {load<uint32_t>(p), load<uint32_t>(p + 4)});
    case Primitive::kDuration: return Value::stamp(t, {load<int32_t>(p), load<int32_t>(p + 4)});
    case Primitive::kString:
    case Primitive::kMessage: break;
  }
  return {};
}

class Decoder {
 public:
  Decoder(const MessageSchema& schema, std::span<const uint8_t> bytes, const std::string& source)
      : schema_(schema), bytes_(bytes), source_(source) {}

  Value run(const DecodeOptions& options) {
    Value v = message(schema_.root());
    if (!options.allow_trailing_bytes && pos_ != bytes_.size())
      fail(pos_, std::to_string(bytes_.size() - pos_) + " bytes left after the last field of " + schema_.root().name +
                     " (the message definition does not match the data)");
    return v;
  }

 private:
  [[noreturn]] void fail(size_t at, const std::string& msg) const {
    throw InputError(ErrorKind::kBadRecord, source_.empty() ? schema_.root().name : source_, 0, 0,
                     "at byte " + std::to_string(at) + " of a " + std::to_string(bytes_.size()) + "-byte " +
                         schema_.root().name + " message: " + msg);
  }
  size_t left() const { return bytes_.size() - pos_; }
  const uint8_t* take(uint64_t n, const MessageSpec& in, const FieldSpec& f) {
    if (n > left())
      fail(pos_, "field '" + f.name + "' of " + in.name + " needs " + std::to_string(n) + " bytes, " +
                     std::to_string(left()) + " left (truncated message)");
    const uint8_t* p = bytes_.data() + pos_;
    pos_ += static_cast<size_t>(n);
    return p;
  }

  // Values that take no bytes (a message of a type whose min_size is 0, i.e. of empty messages
  // and T[0] arrays only; a T[0] array; an array of such messages) are not bounded by the bytes
  // left, so a definition could ask for any number of them (`Empty[16777216]`, nested): at most
  // kMaxEmptyValues per message.
  void countEmpty(uint64_t n) {
    if (n > kMaxEmptyValues - empty_values_)
      fail(pos_, "more than " + std::to_string(kMaxEmptyValues) + " values that take no bytes (empty messages, T[0] arrays) in a " +
                     schema_.root().name + " message (the message definition does not match the data)");
    empty_values_ += n;
  }

  Value message(const MessageSpec& spec) {
    if (spec.min_size == 0) countEmpty(1);
    std::vector<Value> fields;
    fields.reserve(spec.fields.size());
    for (const FieldSpec& f : spec.fields) fields.push_back(field(spec, f));
    return Value::message(&spec, std::move(fields));
  }

  Value single(const MessageSpec& in, const FieldSpec& f) {
    switch (f.type) {
      case Primitive::kMessage: return message(schema_.type(f.message));
      case Primitive::kString: {
        const uint32_t n = load<uint32_t>(take(4, in, f));
        const uint8_t* p = take(n, in, f);
        return Value::string(std::string(reinterpret_cast<const char*>(p), n));
      }
      default: return loadNumber(f.type, take(primitiveSize(f.type), in, f));
    }
  }

  Value field(const MessageSpec& in, const FieldSpec& f) {
    if (f.array == ArrayKind::kNone) return single(in, f);
    uint64_t count = f.fixed_size;
    const uint64_t element_min = f.type == Primitive::kMessage  ? schema_.type(f.message).min_size
                                 : f.type == Primitive::kString ? 4
                                                                : primitiveSize(f.type);
    if (f.array == ArrayKind::kVariable) {
      const size_t at = pos_;
      count = load<uint32_t>(take(4, in, f));
      // Every element takes at least one byte here (empty messages count as one), so a corrupt
      // length cannot make the loop below run longer than the data.
      if (count > left() / std::max<uint64_t>(element_min, 1))
        fail(at, "array '" + f.name + "' of " + in.name + " claims " + std::to_string(count) + " elements of at least " +
                     std::to_string(element_min) + " bytes, " + std::to_string(left()) + " bytes left");
    } else if (element_min > 0 && count > left() / element_min) {
      fail(pos_, "fixed array '" + f.name + "[" + std::to_string(count) + "]' of " + in.name + " needs at least " +
                     std::to_string(count) + " x " + std::to_string(element_min) + " bytes, " + std::to_string(left()) + " left (truncated message)");
    }
    if (f.array == ArrayKind::kFixed && (count == 0 || element_min == 0)) countEmpty(1);  // the array itself
    if (element_min == 0 && count > kMaxEmptyValues - empty_values_) countEmpty(count);  // its elements, before reserving them
    if (isPackable(f.type)) {
      const uint8_t* p = take(count * primitiveSize(f.type), in, f);
      return Value::packedArray(f.type, std::vector<uint8_t>(p, p + count * primitiveSize(f.type)));
    }
    std::vector<Value> items;
    items.reserve(static_cast<size_t>(count));
    for (uint64_t k = 0; k < count; ++k) items.push_back(single(in, f));
    return Value::array(f.type, std::move(items));
  }

  static constexpr uint64_t kMaxEmptyValues = uint64_t{1} << 20;

  const MessageSchema& schema_;
  std::span<const uint8_t> bytes_;
  const std::string& source_;
  size_t pos_ = 0;
  uint64_t empty_values_ = 0;  ///< values that take no bytes so far (countEmpty)
};

}  // namespace

// --- Value --------------------------------------------------------------------------------------

Value Value::boolean(bool b) {
  Value v;
  v.kind_ = Kind::kBool;
  v.type_ = Primitive::kBool;
  v.num_.b = b;
  return v;
}
Value Value::integer(Primitive type, int64_t x) {
  Value v;
  v.kind_ = Kind::kInt;
  v.type_ = type;
  v.num_.i = x;
  return v;
}
Value Value::unsignedInteger(Primitive type, uint64_t x) {
  Value v;
  v.kind_ = Kind::kUInt;
  v.type_ = type;
  v.num_.u = x;
  return v;
}
Value Value::floating(Primitive type, double x) {
  Value v;
  v.kind_ = Kind::kFloat;
  v.type_ = type;
  v.num_.d = x;
  return v;
}
Value Value::string(std::string s) {
  Value v;
  v.kind_ = Kind::kString;
  v.type_ = Primitive::kString;
  v.str_ = std::move(s);
  return v;
}
Value Value::stamp(Primitive type, Stamp s) {
  Value v;
  v.kind_ = type == Primitive::kTime ? Kind::kTime : Kind::kDuration;
  v.type_ = type;
  v.stamp_ = s;
  return v;
}
Value Value::message(const MessageSpec* spec, std::vector<Value> fields) {
  Value v;
  v.kind_ = Kind::kMessage;
  v.type_ = Primitive::kMessage;
  v.spec_ = spec;
  v.items_ = std::move(fields);
  return v;
}
Value Value::array(Primitive element_type, std::vector<Value> items) {
  Value v;
  v.kind_ = Kind::kArray;
  v.type_ = element_type;
  v.items_ = std::move(items);
  return v;
}
Value Value::packedArray(Primitive element_type, std::vector<uint8_t> bytes) {
  Value v;
  v.kind_ = Kind::kArray;
  v.type_ = element_type;
  v.packed_ = true;
  v.packed_bytes_ = std::move(bytes);
  return v;
}

bool Value::isNumber() const {
  return kind_ == Kind::kBool || kind_ == Kind::kInt || kind_ == Kind::kUInt || kind_ == Kind::kFloat;
}

double Value::toDouble() const {
  switch (kind_) {
    case Kind::kBool: return num_.b ? 1.0 : 0.0;
    case Kind::kInt: return static_cast<double>(num_.i);
    case Kind::kUInt: return static_cast<double>(num_.u);
    case Kind::kFloat: return num_.d;
    case Kind::kTime:
    case Kind::kDuration: return stamp_.toSec();
    default: kindError("a number, time or duration", kind_);
  }
}
int64_t Value::toInt() const {
  if (kind_ == Kind::kBool) return num_.b ? 1 : 0;
  if (kind_ == Kind::kInt) return num_.i;
  if (kind_ == Kind::kUInt && num_.u <= static_cast<uint64_t>(INT64_MAX)) return static_cast<int64_t>(num_.u);
  kindError("an integer (within int64)", kind_);
}
uint64_t Value::toUInt() const {
  if (kind_ == Kind::kBool) return num_.b ? 1 : 0;
  if (kind_ == Kind::kUInt) return num_.u;
  if (kind_ == Kind::kInt && num_.i >= 0) return static_cast<uint64_t>(num_.i);
  kindError("an unsigned integer", kind_);
}
const std::string& Value::str() const {
  if (kind_ != Kind::kString) kindError("a string", kind_);
  return str_;
}
Stamp Value::stampValue() const {
  if (kind_ != Kind::kTime && kind_ != Kind::kDuration) kindError("a time or duration", kind_);
  return stamp_;
}

size_t Value::size() const {
  if (kind_ != Kind::kArray) return 0;
  return packed_ ? packed_bytes_.size() / primitiveSize(type_) : items_.size();
}

Value Value::element(size_t i) const {
  if (kind_ != Kind::kArray) kindError("an array", kind_);
  if (i >= size())
    throw InputError(ErrorKind::kBadFieldPath, "field value", 0, 0,
                     "index " + std::to_string(i) + " out of range (the array has " + std::to_string(size()) + " elements)");
  if (packed_) return loadNumber(type_, packed_bytes_.data() + i * primitiveSize(type_));
  return items_[i];
}

const Value* Value::field(std::string_view name) const {
  if (kind_ != Kind::kMessage || spec_ == nullptr) return nullptr;
  const int k = spec_->findField(name);
  return k < 0 ? nullptr : &items_[static_cast<size_t>(k)];
}

struct Value::Resolved {
  const Value* ref = nullptr;
  std::optional<Value> owned;  // a packed array's element or a stamp's part
  const Value& value() const { return owned ? *owned : *ref; }
};

Value::Resolved Value::resolve(std::string_view path) const {
  Resolved r;
  r.ref = this;
  size_t pos = 0;
  std::string where = spec_ != nullptr ? spec_->name : "the value";
  if (path.empty()) pathError(path, 0, "empty field path");
  while (pos < path.size()) {
    const Value& cur = r.value();
    size_t end = pos;
    while (end < path.size() && path[end] != '.' && path[end] != '[') ++end;
    const std::string_view name = path.substr(pos, end - pos);
    if (name.empty()) pathError(path, pos, "expected a field name");
    if (cur.kind_ == Kind::kTime || cur.kind_ == Kind::kDuration) {
      int64_t part = 0;
      if (name == "sec" || name == "secs") part = cur.stamp_.sec;
      else if (name == "nsec" || name == "nsecs") part = cur.stamp_.nsec;
      else pathError(path, pos, "a " + std::string(primitiveName(cur.type_)) + " has only .sec and .nsec, not '" + std::string(name) + "'");
      r.owned = Value::integer(Primitive::kInt64, part);
    } else if (cur.kind_ == Kind::kMessage) {
      const Value* f = cur.field(name);
      if (f == nullptr) {
        std::string have;
        for (const FieldSpec& fs : cur.spec_->fields) have += (have.empty() ? "" : ", ") + fs.name;
        pathError(path, pos, where + " has no field '" + std::string(name) + "' (fields: " + have + ")");
      }
      where += "." + std::string(name);
      r.owned.reset();
      r.ref = f;
    } else {
      pathError(path, pos, where + " is not a message: no field '" + std::string(name) + "'");
    }
    pos = end;
    while (pos < path.size() && path[pos] == '[') {
      const size_t close = path.find(']', pos);
      if (close == std::string_view::npos) pathError(path, pos, "unterminated '['");
      const std::string_view digits = path.substr(pos + 1, close - pos - 1);
      uint64_t index = 0;
      const auto res = std::from_chars(digits.data(), digits.data() + digits.size(), index);
      if (digits.empty() || res.ec != std::errc() || res.ptr != digits.data() + digits.size())
        pathError(path, pos + 1, "expected an index, got '" + std::string(digits) + "'");
      const Value& arr = r.value();
      if (arr.kind_ != Kind::kArray) pathError(path, pos, where + " is not an array");
      if (index >= arr.size())
        pathError(path, pos + 1, "index " + std::to_string(index) + " out of range: " + where + " has " +
                                     std::to_string(arr.size()) + " elements");
      if (arr.packed_) {
        Value e = arr.element(static_cast<size_t>(index));
        r.owned = std::move(e);
      } else {
        r.ref = &arr.items_[static_cast<size_t>(index)];
        r.owned.reset();
      }
      where += "[" + std::to_string(index) + "]";
      pos = close + 1;
    }
    if (pos < path.size()) {
      if (path[pos] != '.') pathError(path, pos, "expected '.' or '['");
      ++pos;
      if (pos == path.size()) pathError(path, pos, "expected a field name after '.'");
    }
  }
  return r;
}

Value Value::get(std::string_view path) const { return resolve(path).value(); }

double Value::number(std::string_view path) const {
  const Resolved r = resolve(path);
  const Value& v = r.value();
  if (!v.isNumber() && v.kind_ != Kind::kTime && v.kind_ != Kind::kDuration)
    pathError(path, 0, "'" + std::string(path) + "' is not a number, time or duration");
  return v.toDouble();
}

std::string Value::text(std::string_view path) const {
  const Resolved r = resolve(path);
  if (r.value().kind_ != Kind::kString) pathError(path, 0, "'" + std::string(path) + "' is not a string");
  return r.value().str_;
}

namespace {
void leaves(const Value& v, std::string& path, const std::function<void(const std::string&, const Value&)>& visit) {
  if (v.kind() == Value::Kind::kMessage) {
    const size_t base = path.size();
    for (size_t k = 0; k < v.children().size(); ++k) {
      if (base > 0) path += '.';
      path += v.spec()->fields[k].name;
      leaves(v.children()[k], path, visit);
      path.resize(base);
    }
  } else if (v.kind() == Value::Kind::kArray) {
    const size_t base = path.size();
    path += "#size";
    visit(path, Value::unsignedInteger(Primitive::kUInt32, v.size()));
    path.resize(base);
    for (size_t k = 0; k < v.size(); ++k) {
      path += '[' + std::to_string(k) + ']';
      if (v.packed()) leaves(v.element(k), path, visit);
      else leaves(v.children()[k], path, visit);
      path.resize(base);
    }
  } else {
    visit(path, v);
  }
}
}  // namespace

void Value::forEachLeaf(const std::function<void(const std::string&, const Value&)>& visit) const {
  std::string path;
  leaves(*this, path, visit);
}

Value decodeMessage(const MessageSchema& schema, std::span<const uint8_t> bytes, const std::string& source,
                    const DecodeOptions& options) {
  return Decoder(schema, bytes, source).run(options);
}

}  // namespace proprio::bag

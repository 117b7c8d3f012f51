#include "proprio/bag/message_schema.hpp"

#include <algorithm>
#include <charconv>
#include <map>
#include <optional>

#include "proprio/core/error.hpp"

namespace proprio::bag {

std::string_view primitiveName(Primitive p) {
  switch (p) {
    case Primitive::kBool: return "bool";
    case Primitive::kInt8: return "int8";
    case Primitive::kUInt8: return "uint8";
    case Primitive::kInt16: return "int16";
    case Primitive::kUInt16: return "uint16";
    case Primitive::kInt32: return "int32";
    case Primitive::kUInt32: return "uint32";
    case Primitive::kInt64: return "int64";
    case Primitive::kUInt64: return "uint64";
    case Primitive::kFloat32: return "float32";
    case Primitive::kFloat64: return "float64";
    case Primitive::kString: return "string";
    case Primitive::kTime: return "time";
    case Primitive::kDuration: return "duration";
    case Primitive::kMessage: return "message";
  }
  return "unknown";
}

uint32_t primitiveSize(Primitive p) {
  switch (p) {
    case Primitive::kBool:
    case Primitive::kInt8:
    case Primitive::kUInt8: return 1;
    case Primitive::kInt16:
    case Primitive::kUInt16: return 2;
    case Primitive::kInt32:
    case Primitive::kUInt32:
    case Primitive::kFloat32: return 4;
    case Primitive::kInt64:
    case Primitive::kUInt64:
    case Primitive::kFloat64:
    case Primitive::kTime:
    case Primitive::kDuration: return 8;
    case Primitive::kString:
    case Primitive::kMessage: return 0;
  }
  return 0;
}

int MessageSpec::findField(std::string_view field) const {
  for (size_t k = 0; k < fields.size(); ++k)
    if (fields[k].name == field) return static_cast<int>(k);
  return -1;
}

namespace {

// Largest N accepted in T[N]; larger is taken as a corrupt definition.
constexpr uint32_t kMaxFixedArray = 1u << 24;

std::optional<Primitive> builtin(std::string_view t) {
  static const std::pair<std::string_view, Primitive> table[] = {
      {"bool", Primitive::kBool},       {"int8", Primitive::kInt8},       {"byte", Primitive::kInt8},
      {"uint8", Primitive::kUInt8},     {"char", Primitive::kUInt8},      {"int16", Primitive::kInt16},
      {"uint16", Primitive::kUInt16},   {"int32", Primitive::kInt32},     {"uint32", Primitive::kUInt32},
      {"int64", Primitive::kInt64},     {"uint64", Primitive::kUInt64},   {"float32", Primitive::kFloat32},
      {"float64", Primitive::kFloat64}, {"string", Primitive::kString},   {"time", Primitive::kTime},
      {"duration", Primitive::kDuration}};
  for (const auto& [name, p] : table)
    if (name == t) return p;
  return std::nullopt;
}

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view packageOf(std::string_view full) {
  const size_t slash = full.find('/');
  return slash == std::string_view::npos ? std::string_view{} : full.substr(0, slash);
}
std::string_view shortName(std::string_view full) {
  const size_t slash = full.rfind('/');
  return slash == std::string_view::npos ? full : full.substr(slash + 1);
}

struct Section {
  std::string name;       // full type name
  std::string_view text;  // the .msg text
  int first_line = 1;     // line of `text` in the whole definition
};

struct RawField {
  std::string type;  // as written, without the array suffix
  FieldSpec spec;
  int line = 0;
  int column = 0;
};

class Parser {
 public:
  Parser(std::string_view root_type, std::string_view definition, std::string source)
      : root_type_(root_type), definition_(definition), source_(std::move(source)) {
    if (source_.empty()) source_ = std::string(root_type);
  }

  std::vector<MessageSpec> run() {
    if (root_type_.empty()) fail(0, 0, "empty message type name");
    split();
    std::vector<MessageSpec> out;
    index_of_.clear();
    resolve(sections_[0], out, 0, 0, 0);
    return out;
  }

 private:
  [[noreturn]] void fail(int line, int column, const std::string& msg) const {
    throw InputError(ErrorKind::kBadDefinition, source_, line, column,
                     "message definition of " + std::string(root_type_) + ": " + msg);
  }

  // Splits the definition at lines of '=' (at least 3), each followed by `MSG: pkg/Type`.
  void split() {
    std::vector<std::pair<size_t, size_t>> lines;  // [begin, end) of each line, without '\n'
    for (size_t pos = 0; pos <= definition_.size();) {
      size_t eol = definition_.find('\n', pos);
      if (eol == std::string_view::npos) eol = definition_.size();
      lines.emplace_back(pos, eol);
      pos = eol + 1;
    }
    auto trimmed = [&](size_t k) {
      std::string_view l = definition_.substr(lines[k].first, lines[k].second - lines[k].first);
      while (!l.empty() && isSpace(l.back())) l.remove_suffix(1);
      return l;
    };
    Section current{std::string(root_type_), {}, 1};
    size_t begin = 0;
    for (size_t k = 0; k < lines.size(); ++k) {
      const std::string_view l = trimmed(k);
      if (l.size() < 3 || l.find_first_not_of('=') != std::string_view::npos) continue;
      current.text = definition_.substr(begin, lines[k].first - begin);
      sections_.push_back(std::move(current));
      const int header_line = static_cast<int>(k) + 2;
      if (k + 1 >= lines.size() || trimmed(k + 1).substr(0, 4) != "MSG:")
        fail(header_line, 1, "expected `MSG: pkg/Type` after a line of '='");
      std::string_view name = trimmed(k + 1).substr(4);
      while (!name.empty() && isSpace(name.front())) name.remove_prefix(1);
      if (name.empty() || name.find_first_of(" \t") != std::string_view::npos)
        fail(header_line, 5, "bad type name after `MSG:`");
      current = Section{std::string(name), {}, header_line + 1};
      begin = k + 2 < lines.size() ? lines[k + 2].first : definition_.size();
      ++k;
    }
    current.text = definition_.substr(begin);
    sections_.push_back(std::move(current));
  }

  std::vector<RawField> parseFields(const Section& s) const {
    std::vector<RawField> fields;
    size_t pos = 0;
    int line = s.first_line;
    const std::string_view text = s.text;
    while (pos < text.size()) {
      size_t eol = text.find('\n', pos);
      if (eol == std::string_view::npos) eol = text.size();
      const std::string_view raw = text.substr(pos, eol - pos);
      parseLine(raw, line, fields);
      pos = eol + 1;
      ++line;
    }
    return fields;
  }

  void parseLine(std::string_view l, int line, std::vector<RawField>& fields) const {
    const size_t hash = l.find('#');
    const size_t eq = l.find('=');
    if (eq != std::string_view::npos && (hash == std::string_view::npos || eq < hash)) return;  // constant
    if (hash != std::string_view::npos) l = l.substr(0, hash);
    size_t a = 0;
    while (a < l.size() && isSpace(l[a])) ++a;
    if (a == l.size()) return;  // blank or comment
    size_t b = a;
    while (b < l.size() && !isSpace(l[b])) ++b;
    std::string_view type = l.substr(a, b - a);
    size_t c = b;
    while (c < l.size() && isSpace(l[c])) ++c;
    size_t d = c;
    while (d < l.size() && !isSpace(l[d])) ++d;
    const std::string_view name = l.substr(c, d - c);
    size_t e = d;
    while (e < l.size() && isSpace(l[e])) ++e;
    if (name.empty()) fail(line, static_cast<int>(a) + 1, "expected `TYPE NAME`, got '" + std::string(type) + "'");
    if (e != l.size()) fail(line, static_cast<int>(e) + 1, "unexpected text after the field name '" + std::string(name) + "'");
    for (size_t k = 0; k < name.size(); ++k) {
      const char ch = name[k];
      const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || ch == '_' || (k > 0 && ch >= '0' && ch <= '9');
      if (!ok) fail(line, static_cast<int>(c + k) + 1, "bad field name '" + std::string(name) + "'");
    }
    RawField f;
    f.line = line;
    f.column = static_cast<int>(a) + 1;
    f.spec.name = std::string(name);
    const size_t bracket = type.find('[');
    if (bracket != std::string_view::npos) {
      if (type.back() != ']') fail(line, static_cast<int>(a + bracket) + 1, "unterminated array suffix in '" + std::string(type) + "'");
      const std::string_view n = type.substr(bracket + 1, type.size() - bracket - 2);
      if (n.empty()) {
        f.spec.array = ArrayKind::kVariable;
      } else {
        uint64_t v = 0;
        const auto r = std::from_chars(n.data(), n.data() + n.size(), v);
        if (r.ec != std::errc() || r.ptr != n.data() + n.size() || v > kMaxFixedArray)
          fail(line, static_cast<int>(a + bracket) + 2,
               "bad array size '" + std::string(n) + "' (expected 0.." + std::to_string(kMaxFixedArray) + ")");
        f.spec.array = ArrayKind::kFixed;
        f.spec.fixed_size = static_cast<uint32_t>(v);
      }
      type = type.substr(0, bracket);
    }
    if (type.empty()) fail(line, f.column, "empty field type");
    f.type = std::string(type);
    fields.push_back(std::move(f));
  }

  const Section* findSection(std::string_view name) const {
    for (const auto& s : sections_)
      if (s.name == name) return &s;
    return nullptr;
  }

  // The section a field type names, seen from the section of package `pkg`.
  const Section* lookup(std::string_view type, std::string_view pkg) const {
    if (type == "Header") {
      if (const Section* s = findSection("std_msgs/Header")) return s;
      return findSection("roslib/Header");
    }
    if (type.find('/') != std::string_view::npos) {
      if (const Section* s = findSection(type)) return s;
      if (type == "roslib/Header") return findSection("std_msgs/Header");
      return nullptr;
    }
    if (const Section* s = findSection(std::string(pkg) + "/" + std::string(type))) return s;
    const Section* found = nullptr;
    for (const auto& s : sections_)
      if (shortName(s.name) == type) {
        if (found != nullptr) return nullptr;  // ambiguous
        found = &s;
      }
    return found;
  }

  // Resolves `s` into `out` (depth-first), returns its index; detects recursive types and
  // nesting deeper than kMaxDepth (which the decoder's recursion would follow).
  int resolve(const Section& s, std::vector<MessageSpec>& out, int line, int column, int depth) {
    if (auto it = index_of_.find(s.name); it != index_of_.end()) {
      if (out[static_cast<size_t>(it->second)].min_size == kVisiting)
        fail(line, column, "type " + s.name + " contains itself");
      return it->second;
    }
    if (depth > kMaxDepth)
      fail(line, column, "types nested more than " + std::to_string(kMaxDepth) + " levels deep (at " + s.name + ")");
    const int index = static_cast<int>(out.size());
    index_of_[s.name] = index;
    out.push_back({});
    out.back().name = s.name;
    out.back().min_size = kVisiting;
    std::vector<FieldSpec> fields;
    uint64_t min_size = 0;
    for (RawField& f : parseFields(s)) {
      for (const FieldSpec& g : fields)
        if (g.name == f.spec.name) fail(f.line, f.column, "field '" + f.spec.name + "' defined twice in " + s.name);
      uint64_t element_min = 0;
      if (auto p = builtin(f.type)) {
        f.spec.type = *p;
        element_min = *p == Primitive::kString ? 4 : primitiveSize(*p);
      } else {
        const Section* dep = lookup(f.type, packageOf(s.name));
        if (dep == nullptr)
          fail(f.line, f.column, "unknown type '" + f.type + "' of field '" + f.spec.name + "' in " + s.name +
                                     " (no builtin and no `MSG: ` section of that name)");
        f.spec.type = Primitive::kMessage;
        f.spec.message = resolve(*dep, out, f.line, f.column, depth + 1);
        element_min = out[static_cast<size_t>(f.spec.message)].min_size;
      }
      // Saturated at kMaxMinSize (no message is that large), so that nesting cannot overflow.
      if (f.spec.array == ArrayKind::kVariable) min_size += 4;
      else if (f.spec.array == ArrayKind::kFixed) min_size += std::min(element_min * f.spec.fixed_size, kMaxMinSize);
      else min_size += element_min;
      min_size = std::min(min_size, kMaxMinSize);
      fields.push_back(std::move(f.spec));
    }
    out[static_cast<size_t>(index)].fields = std::move(fields);
    out[static_cast<size_t>(index)].min_size = min_size;
    return index;
  }

  static constexpr uint64_t kVisiting = ~uint64_t{0};
  // Deepest nesting of message types accepted (real ROS types nest a few levels).
  static constexpr int kMaxDepth = 100;
  static constexpr uint64_t kMaxMinSize = uint64_t{1} << 36;

  std::string_view root_type_;
  std::string_view definition_;
  std::string source_;
  std::vector<Section> sections_;
  std::map<std::string, int, std::less<>> index_of_;
};

}  // namespace

MessageSchema MessageSchema::parse(std::string_view type, std::string_view definition, std::string source) {
  MessageSchema schema;
  schema.types_ = Parser(type, definition, std::move(source)).run();
  return schema;
}

}  // namespace proprio::bag

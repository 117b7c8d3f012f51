// proprio::bag::MessageSchema and the decoder on hand-written definitions and bytes: builtins and
// aliases, constants and comments, name resolution, arrays, field paths and their errors, and
// every truncation of a message.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "proprio/bag/message_schema.hpp"
#include "proprio/bag/message_value.hpp"
#include "proprio/core/error.hpp"

namespace proprio::bag {
namespace {

const std::string kSep = "\n================================================================================\n";

// Little-endian serializer for the hand-built messages.
struct Bytes {
  std::vector<uint8_t> b;
  template <typename T>
  Bytes& put(T v) {
    uint8_t raw[sizeof v];
    std::memcpy(raw, &v, sizeof v);
    b.insert(b.end(), raw, raw + sizeof v);
    return *this;
  }
  Bytes& str(const std::string& s) {
    put<uint32_t>(static_cast<uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
    return *this;
  }
};

const std::string kLeg =
    "# comment line\n"
    "int32 MAX=10          # constant\n"
    "string LABEL=a # b=c   # string constant with '#' and '='\n"
    "Header header\n"
    "byte b   # int8\n"
    "char c   # uint8\n"
    "bool ok\n"
    "Motor[2] motors\n"
    "test_pkg/Motor extra\n"
    "float64[] values\n"
    "duration d\n" +
    kSep + "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n" + kSep +
    "MSG: test_pkg/Motor\nfloat32 q\nint16[3] t\n";

std::vector<uint8_t> legBytes() {
  Bytes w;
  w.put<uint32_t>(7).put<uint32_t>(100).put<uint32_t>(250).str("leg");
  w.put<int8_t>(-3).put<uint8_t>(250).put<uint8_t>(1);
  for (int m = 0; m < 3; ++m) w.put<float>(0.5f * float(m)).put<int16_t>(int16_t(m)).put<int16_t>(-1).put<int16_t>(int16_t(-32768));
  w.put<uint32_t>(2).put<double>(1.25).put<double>(-2.5);
  w.put<int32_t>(-1).put<int32_t>(-500000000);
  return w.b;
}

TEST(MessageSchema, ParsesBuiltinsAliasesConstantsAndDependencies) {
  const MessageSchema s = MessageSchema::parse("test_pkg/Leg", kLeg);
  ASSERT_EQ(s.types().size(), 3u);
  const MessageSpec& leg = s.root();
  EXPECT_EQ(leg.name, "test_pkg/Leg");
  ASSERT_EQ(leg.fields.size(), 8u);  // constants and comments skipped
  EXPECT_EQ(leg.fields[0].name, "header");
  EXPECT_EQ(s.type(leg.fields[0].message).name, "std_msgs/Header");
  EXPECT_EQ(leg.fields[1].type, Primitive::kInt8);
  EXPECT_EQ(leg.fields[2].type, Primitive::kUInt8);
  EXPECT_EQ(leg.fields[4].array, ArrayKind::kFixed);
  EXPECT_EQ(leg.fields[4].fixed_size, 2u);
  EXPECT_EQ(s.type(leg.fields[4].message).name, "test_pkg/Motor");  // package-relative name
  EXPECT_EQ(leg.fields[5].message, leg.fields[4].message);        // same type by full name
  EXPECT_EQ(leg.fields[6].array, ArrayKind::kVariable);
  // header 4+8+4, b c ok 3, 3 motors of 4+6, values length 4, duration 8
  EXPECT_EQ(leg.min_size, 16u + 3u + 30u + 4u + 8u);
}

TEST(MessageDecode, DecodesAndResolvesPaths) {
  const MessageSchema s = MessageSchema::parse("test_pkg/Leg", kLeg);
  const std::vector<uint8_t> bytes = legBytes();
  const Value v = decodeMessage(s, bytes);
  EXPECT_EQ(v.number("header.seq"), 7);
  EXPECT_DOUBLE_EQ(v.number("header.stamp"), 100.00000025);
  EXPECT_EQ(v.number("header.stamp.sec"), 100);
  EXPECT_EQ(v.number("header.stamp.nsecs"), 250);
  EXPECT_EQ(v.text("header.frame_id"), "leg");
  EXPECT_EQ(v.number("b"), -3);
  EXPECT_EQ(v.number("c"), 250);
  EXPECT_EQ(v.get("ok").kind(), Value::Kind::kBool);
  EXPECT_EQ(v.number("ok"), 1);
  EXPECT_EQ(v.number("motors[1].q"), 0.5);
  EXPECT_EQ(v.number("motors[1].t[0]"), 1);
  EXPECT_EQ(v.number("motors[0].t[2]"), -32768);
  EXPECT_EQ(v.number("extra.q"), 1.0);
  EXPECT_EQ(v.get("values").size(), 2u);
  EXPECT_EQ(v.number("values[1]"), -2.5);
  EXPECT_EQ(v.get("d").kind(), Value::Kind::kDuration);
  EXPECT_DOUBLE_EQ(v.number("d"), -1.5);
  int leaves = 0;
  v.forEachLeaf([&](const std::string&, const Value&) { ++leaves; });
  EXPECT_EQ(leaves, 3 + 3 + (1 + 2 * (1 + 1 + 3)) + (1 + 1 + 3) + (1 + 2) + 1);  // incl. the #size entries
}

TEST(MessageDecode, FieldPathErrorsNameThePath) {
  const MessageSchema s = MessageSchema::parse("test_pkg/Leg", kLeg);
  const Value v = decodeMessage(s, legBytes());
  const auto error = [&](const std::string& path) {
    try {
      (void)v.number(path);
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadFieldPath);
      EXPECT_EQ(e.file(), path);
      return std::string(e.message());
    }
    ADD_FAILURE() << path << ": no error";
    return std::string();
  };
  EXPECT_NE(error("motors[2].q").find("index 2 out of range: test_pkg/Leg.motors has 2 elements"), std::string::npos);
  EXPECT_NE(error("motors[0].tau").find("test_pkg/Leg.motors[0] has no field 'tau' (fields: q, t)"), std::string::npos);
  EXPECT_NE(error("header.frame_id").find("is not a number"), std::string::npos);
  EXPECT_NE(error("ok[0]").find("test_pkg/Leg.ok is not an array"), std::string::npos);
  EXPECT_NE(error("values[x]").find("expected an index"), std::string::npos);
  EXPECT_NE(error("header..seq").find("expected a field name"), std::string::npos);
  EXPECT_NE(error("header.stamp.usec").find("only .sec and .nsec"), std::string::npos);
  try {
    (void)v.number("motors[0].tau");
  } catch (const InputError& e) {
    EXPECT_EQ(e.column(), 11);  // 1-based column of `tau`
  }
}

TEST(MessageDecode, EveryTruncationAndTrailingBytesAreErrors) {
  const MessageSchema s = MessageSchema::parse("test_pkg/Leg", kLeg);
  const std::vector<uint8_t> bytes = legBytes();
  for (size_t n = 0; n < bytes.size(); ++n) {
    try {
      (void)decodeMessage(s, std::span<const uint8_t>(bytes.data(), n), "leg");
      ADD_FAILURE() << "decoded a message cut at " << n << " bytes";
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadRecord);
      EXPECT_EQ(e.file(), "leg");
    }
  }
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_THROW((void)decodeMessage(s, longer), InputError);
  EXPECT_NO_THROW((void)decodeMessage(s, longer, "", DecodeOptions{.allow_trailing_bytes = true}));
}

TEST(MessageDecode, HugeArrayLengthIsBoundedByTheBytesLeft) {
  const MessageSchema s = MessageSchema::parse("p/Big", "uint8[] data\nstring[] names\nEmpty[] nothing\n" + kSep + "MSG: p/Empty\n");
  Bytes w;
  w.put<uint32_t>(0xffffffffu);
  try {
    (void)decodeMessage(s, w.b);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("array 'data' of p/Big claims 4294967295 elements"), std::string::npos) << e.what();
  }
  Bytes e;
  e.put<uint32_t>(0).put<uint32_t>(0).put<uint32_t>(0x7fffffffu);  // empty messages: bounded too
  EXPECT_THROW((void)decodeMessage(s, e.b), InputError);
  Bytes ok;
  ok.put<uint32_t>(2).put<uint8_t>(9).put<uint8_t>(8).put<uint32_t>(1).str("x").put<uint32_t>(0);
  const Value v = decodeMessage(s, ok.b);
  EXPECT_EQ(v.number("data[1]"), 8);
  EXPECT_EQ(v.text("names[0]"), "x");
}

TEST(MessageDecode, ValuesWithoutBytesAreBounded) {
  // Empty messages and T[0] arrays take no bytes, so no byte bound limits them: a definition
  // asking for 2^24 (or 2^48, nested) of them is refused instead of allocated (a bag with such a definition made fuzz_bag time out).
  const auto refuses = [](const std::string& definition) {
    const MessageSchema s = MessageSchema::parse("p/Big", definition);
    try {
      (void)decodeMessage(s, std::vector<uint8_t>{});
      ADD_FAILURE() << definition;
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadRecord);
      EXPECT_NE(e.message().find("values that take no bytes"), std::string::npos) << e.what();
    }
  };
  refuses("Empty[16777216] a" + kSep + "MSG: p/Empty\n");
  refuses("E2[16777216] a" + kSep + "MSG: p/E2\nEmpty[16777216] b" + kSep + "MSG: p/Empty\n");
  std::string zero_arrays;
  for (int k = 0; k < 300; ++k) zero_arrays += "uint8[0] z" + std::to_string(k) + "\n";
  refuses("Z[16777216] a" + kSep + "MSG: p/Z\n" + zero_arrays);
  // A few of them decode.
  const MessageSchema few = MessageSchema::parse("p/Few", "Empty[3] a\nuint8[0] b\nEmpty c\nuint8 x" + kSep + "MSG: p/Empty\n");
  const Value v = decodeMessage(few, std::vector<uint8_t>{7});
  EXPECT_EQ(v.get("a").size(), 3u);
  EXPECT_EQ(v.get("b").size(), 0u);
  EXPECT_EQ(v.number("x"), 7);
}

TEST(MessageDecode, RandomBytesNeverCrash) {
  const MessageSchema s = MessageSchema::parse("test_pkg/Leg", kLeg);
  std::mt19937 rng(3);
  int ok = 0, errors = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> bytes = legBytes();
    for (int k = 0; k < 1 + trial % 3; ++k) bytes[rng() % bytes.size()] = static_cast<uint8_t>(rng());
    try {
      (void)decodeMessage(s, bytes);
      ++ok;
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(errors, 0);
}

InputError parseError(const std::string& type, const std::string& text) {
  try {
    (void)MessageSchema::parse(type, text, "def.msg");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "parsed: " << text;
  return InputError(ErrorKind::kIo, "", 0, 0, "");
}

TEST(MessageSchema, ErrorsGiveLineAndColumn) {
  InputError e = parseError("p/A", "int32 a\n  Foo b\n");
  EXPECT_EQ(e.kind(), ErrorKind::kBadDefinition);
  EXPECT_EQ(e.file(), "def.msg");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.column(), 3);
  EXPECT_NE(e.message().find("unknown type 'Foo' of field 'b' in p/A"), std::string::npos) << e.what();

  e = parseError("p/A", "int32[x] a\n");
  EXPECT_NE(e.message().find("bad array size 'x'"), std::string::npos) << e.what();
  e = parseError("p/A", "int32\n");
  EXPECT_NE(e.message().find("expected `TYPE NAME`"), std::string::npos) << e.what();
  e = parseError("p/A", "int32 a\nint32 a\n");
  EXPECT_NE(e.message().find("defined twice"), std::string::npos) << e.what();
  e = parseError("p/A", "B b\n" + kSep + "MSG: p/B\nA a\n" + kSep + "MSG: p/A\nint8 x\n");
  EXPECT_NE(e.message().find("contains itself"), std::string::npos) << e.what();
  e = parseError("p/A", "int8 x" + kSep + "p/B\n");
  EXPECT_NE(e.message().find("expected `MSG: pkg/Type`"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 3);
  e = parseError("p/A", "int8 x y\n");
  EXPECT_NE(e.message().find("unexpected text after the field name"), std::string::npos) << e.what();
}

// A chain of `depth` types, each holding the next: p/T0 { T1 f } ... p/T<depth> { uint8 x }.
std::string nestedDefinition(int depth) {
  std::string d = "T1 f";
  for (int k = 1; k < depth; ++k) d += kSep + "MSG: p/T" + std::to_string(k) + "\nT" + std::to_string(k + 1) + " f";
  return d + kSep + "MSG: p/T" + std::to_string(depth) + "\nuint8 x\n";
}

TEST(MessageSchema, NestingDepthIsBounded) {
  // The parser and the decoder recurse once per level: a definition nested 100000 deep overflowed
  // the stack; more than 100 levels is a bad definition.
  const MessageSchema ok = MessageSchema::parse("p/T0", nestedDefinition(100));
  std::string path = "f";
  for (int k = 1; k < 100; ++k) path += ".f";
  EXPECT_EQ(decodeMessage(ok, std::vector<uint8_t>{5}).number(path + ".x"), 5);
  for (int depth : {101, 100000}) {
    const InputError e = parseError("p/T0", nestedDefinition(depth));
    EXPECT_EQ(e.kind(), ErrorKind::kBadDefinition);
    EXPECT_NE(e.message().find("nested more than 100 levels"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace proprio::bag

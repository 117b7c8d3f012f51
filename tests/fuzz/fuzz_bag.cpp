// libFuzzer harness: the ROS1 bag reader and message decoder (datasets/bag). The input is a bag
// file: BagReader opens it (header, index, chunk headers, index data), forEachMessage reads every
// message in time order, and each message is decoded with its connection's schema
// (MessageSchema::parse of the connection's message definition) and its leaves visited. A
// connection whose definition does not parse has its messages skipped; a message that does not
// decode does not stop the others.
#include <map>
#include <optional>

#include "fuzz_common.hpp"
#include "proprio/bag/bag_reader.hpp"
#include "proprio/bag/message_value.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const proprio::fuzz::InputFile file("fuzz.bag");
  file.write(data, size);
  proprio::fuzz::acceptsOrRejects([&] {
    const proprio::bag::BagReader bag(file.path());
    (void)bag.topics();
    (void)bag.startTime();
    (void)bag.endTime();
    std::map<const proprio::bag::Connection*, std::optional<proprio::bag::MessageSchema>> schemas;
    for (const auto& c : bag.connections()) {
      auto& s = schemas[&c];
      proprio::fuzz::acceptsOrRejects([&] { s = proprio::bag::MessageSchema::parse(c.type, c.message_definition, c.topic); });
    }
    uint64_t messages = 0;
    bag.forEachMessage({}, [&](const proprio::bag::MessageRef& m) {
      ++messages;
      const auto it = schemas.find(m.connection);
      proprio::fuzz::check(it != schemas.end(), "a message's connection is one of the bag's");
      if (!it->second) return;
      proprio::fuzz::acceptsOrRejects([&] {
        const proprio::bag::Value v = proprio::bag::decodeMessage(*it->second, m.data, m.connection->topic);
        size_t leaves = 0;
        v.forEachLeaf([&](const std::string&, const proprio::bag::Value&) { ++leaves; });
      });
    });
    proprio::fuzz::check(messages == bag.messageCount(), "forEachMessage visits every message the index counts");
  });
  return 0;
}

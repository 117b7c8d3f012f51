// proprio bag-info BAG: a ROS1 bag's version, size, span, compression and, per topic, the type,
// message count, mean rate and span, from the bag's index (no chunk is read). A bad bag prints
// `bag:offset: error [kind]: ...` and exits with code 2.
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <string>

#include "commands.hpp"
#include "proprio/bag/bag_reader.hpp"

namespace {

using proprio::bag::Time;

std::string utc(Time t) {
  const std::time_t s = static_cast<std::time_t>(t.sec);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  char out[96];
  std::snprintf(out, sizeof out, "%s.%03u UTC (%u.%09u)", buf, t.nsec / 1000000u, t.sec, t.nsec);
  return out;
}

double seconds(Time a, Time b) { return b > a ? static_cast<double>(b.toNs() - a.toNs()) * 1e-9 : 0.0; }

void printBag(const proprio::bag::BagReader& bag) {
  const Time start = bag.startTime(), end = bag.endTime();
  std::printf("path:         %s\n", bag.path().c_str());
  std::printf("version:      %s\n", bag.version().c_str());
  std::printf("size:         %.1f MB (%llu bytes)\n", static_cast<double>(bag.fileSize()) / 1e6,
              static_cast<unsigned long long>(bag.fileSize()));
  std::printf("duration:     %.3f s\n", seconds(start, end));
  std::printf("start:        %s\n", utc(start).c_str());
  std::printf("end:          %s\n", utc(end).c_str());
  std::printf("messages:     %llu\n", static_cast<unsigned long long>(bag.messageCount()));
  // Compression: chunks and bytes per method.
  struct Use {
    size_t chunks = 0;
    uint64_t compressed = 0, uncompressed = 0;
  };
  std::map<std::string, Use> uses;
  for (const auto& c : bag.chunks()) {
    Use& u = uses[c.compression];
    ++u.chunks;
    u.compressed += c.compressed_size;
    u.uncompressed += c.uncompressed_size;
  }
  std::string compression;
  for (const auto& [name, u] : uses) {
    char buf[160];
    if (name == "none")
      std::snprintf(buf, sizeof buf, "none [%zu/%zu chunks]", u.chunks, bag.chunks().size());
    else
      std::snprintf(buf, sizeof buf, "%s [%zu/%zu chunks; %.1f%% of %.1f MB]", name.c_str(), u.chunks, bag.chunks().size(),
                    u.uncompressed > 0 ? 100.0 * static_cast<double>(u.compressed) / static_cast<double>(u.uncompressed) : 0.0,
                    static_cast<double>(u.uncompressed) / 1e6);
    compression += (compression.empty() ? "" : ", ") + std::string(buf);
  }
  std::printf("compression:  %s\n", compression.empty() ? "none (no chunks)" : compression.c_str());
  std::printf("chunks:       %zu\n", bag.chunks().size());

  // Topics (connections on the same topic merged).
  struct Topic {
    std::string type;
    uint64_t count = 0;
    Time first, last;
    bool any = false;
  };
  std::map<std::string, Topic> topics;
  for (const auto& c : bag.connections()) {
    Topic& t = topics[c.topic];
    if (!t.type.empty() && t.type != c.type) t.type += "|";
    if (t.type.find(c.type) == std::string::npos) t.type += c.type;
    t.count += c.message_count;
    if (c.message_count == 0) continue;
    if (!t.any || c.start < t.first) t.first = c.start;
    if (!t.any || c.end > t.last) t.last = c.end;
    t.any = true;
  }
  size_t topic_width = 5, type_width = 4;
  for (const auto& [name, t] : topics) {
    topic_width = std::max(topic_width, name.size());
    type_width = std::max(type_width, t.type.size());
  }
  std::printf("\ntopics:\n  %-*s  %-*s  %10s  %10s  %10s  %14s  %14s\n", static_cast<int>(topic_width), "topic",
              static_cast<int>(type_width), "type", "messages", "rate [Hz]", "span [s]", "first [s]", "last [s]");
  for (const auto& [name, t] : topics) {
    const double span = seconds(t.first, t.last);
    const double rate = t.count > 1 && span > 0 ? static_cast<double>(t.count - 1) / span : 0.0;
    std::printf("  %-*s  %-*s  %10llu  %10.1f  %10.3f  %14.3f  %14.3f\n", static_cast<int>(topic_width), name.c_str(),
                static_cast<int>(type_width), t.type.c_str(), static_cast<unsigned long long>(t.count), rate, span,
                t.first.toSec(), t.last.toSec());
  }
}

PROPRIO_COMMAND({"bag-info", "Print a ROS1 bag's topics, types, message counts, rates and spans", 15, [](CLI::App& sub) {
                   auto path = std::make_shared<std::string>();
                   sub.add_option("BAG", *path, "A ROS1 bag (format 2.0)")->required();
                   sub.callback([path] { printBag(proprio::bag::BagReader(*path)); });
                 }});

}  // namespace

// A self-contained reader of ROS1 bags, format 2.0 (http://wiki.ros.org/Bags/Format/2.0): no ROS
// installation, chunks uncompressed, bz2 (libbz2) or lz4 (liblz4, the LZ4 frame format roslz4
// writes). The bag's index (connection and chunk-info records behind the bag header's
// index_pos) and the index data records after each chunk give the connections, per-connection
// counts and time spans without reading the chunks; messages are read chunk by chunk and handed out in receive-time order.
//
// Every malformed input throws InputError (file = the bag's path, line = the byte offset of the
// record at fault, or 0 beyond 2^31; the message says "byte offset N"): not a bag, a truncated
// file, an unknown chunk compression (named), a record header field missing, sizes that do not
// add up. Nothing is read outside the bounds checked first.
#pragma once

#include <compare>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace proprio::bag {

/// ROS time: seconds and nanoseconds since the epoch, as stored in a bag (two uint32).
struct Time {
  uint32_t sec = 0;
  uint32_t nsec = 0;
  /// sec + 1e-9 nsec.
  double toSec() const { return static_cast<double>(sec) + 1e-9 * static_cast<double>(nsec); }
  /// 1e9 sec + nsec (nsec above 1e9 is kept as written).
  uint64_t toNs() const { return uint64_t{sec} * 1000000000ull + nsec; }
  friend bool operator==(const Time& a, const Time& b) { return a.toNs() == b.toNs(); }
  friend std::strong_ordering operator<=>(const Time& a, const Time& b) { return a.toNs() <=> b.toNs(); }
};

/// One connection (a topic with a message type) as its connection record gives it, and what the
/// index says about its messages.
struct Connection {
  uint32_t id = 0;                 ///< the bag's connection id (`conn`)
  std::string topic;               ///< e.g. "/imu"
  std::string type;                ///< e.g. "sensor_msgs/Imu"
  std::string md5sum;              ///< of the message definition, as the writer gave it
  std::string message_definition;  ///< full text with the `MSG: pkg/Type` sections of its dependencies
  std::string callerid;            ///< the publishing node; empty when the record has none
  bool latching = false;           ///< `latching=1` in the record
  uint64_t message_count = 0;      ///< messages in the bag on this connection (from the chunk infos)
  Time start, end;                 ///< receive times of its first and last message (index data records)
};

/// One chunk as the index and its record header describe it.
struct ChunkSummary {
  uint64_t position = 0;           ///< byte offset of the chunk record
  std::string compression;         ///< "none", "bz2" or "lz4"
  uint64_t compressed_size = 0;    ///< bytes of chunk data in the file
  uint64_t uncompressed_size = 0;  ///< bytes of records once decompressed
  Time start, end;                 ///< receive times of its first and last message
  uint64_t message_count = 0;
};

struct BagOptions {
  /// Largest uncompressed chunk accepted [bytes]; a larger `size` field is taken as corrupt
  /// rather than allocated (rosbag writes ~768 KiB chunks by default).
  uint64_t max_chunk_bytes = uint64_t{1} << 30;
};

/// A message as read from a chunk. `data` (the serialized message) is valid only during the call
/// that receives it.
struct MessageRef {
  const Connection* connection = nullptr;
  Time time;                             ///< receive time (the record's `time` field)
  std::span<const uint8_t> data;
};

class BagReader {
 public:
  /// Opens `path`, checks the magic and reads the bag header and the index. Throws InputError.
  explicit BagReader(std::string path, BagOptions options = {});
  ~BagReader();
  BagReader(BagReader&& other) noexcept;
  BagReader& operator=(BagReader&& other) noexcept;
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  const std::string& path() const { return path_; }
  /// "2.0" (the only version read).
  std::string version() const { return "2.0"; }
  uint64_t fileSize() const { return file_size_; }

  /// In connection-id order.
  const std::vector<Connection>& connections() const { return connections_; }
  /// In file order.
  const std::vector<ChunkSummary>& chunks() const { return chunks_; }
  /// The connections on `topic` (a topic may have several, e.g. from two publishers).
  std::vector<const Connection*> connectionsOnTopic(std::string_view topic) const;
  /// Distinct topics, sorted.
  std::vector<std::string> topics() const;

  uint64_t messageCount() const;
  /// Receive time of the first and the last message (zero for a bag without messages).
  Time startTime() const;
  Time endTime() const;

  /// Calls `visit` for every message on `topics` (every topic when empty) in receive-time order;
  /// messages with equal times keep their file order. Reads one chunk at a time (chunks that
  /// overlap in time are merged). A topic the bag lacks throws InputError listing the bag's topics.
  void forEachMessage(const std::vector<std::string>& topics, const std::function<void(const MessageRef&)>& visit) const;

 private:
  struct ChunkEntry {
    uint64_t data_offset = 0;                              ///< first byte of the chunk's data
    std::vector<std::pair<uint32_t, uint32_t>> counts;     ///< (connection id, messages) from its chunk info
  };
  void readIndex(uint32_t connection_count, uint32_t chunk_count);
  void readChunkHeader(size_t chunk, std::vector<char>& spans_seen);
  const Connection* connectionById(uint32_t id) const;
  void readAt(uint64_t offset, void* out, uint64_t size, const char* what) const;

  std::string path_;
  BagOptions options_;
  int fd_ = -1;
  uint64_t file_size_ = 0;
  uint64_t index_pos_ = 0;
  std::vector<Connection> connections_;
  std::vector<ChunkSummary> chunks_;
  std::vector<ChunkEntry> chunk_entries_;  ///< parallel to chunks_
};

}  // namespace proprio::bag

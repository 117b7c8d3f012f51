#include "proprio/bag/bag_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstring>
#include <memory>
#include <optional>
#include <set>
#include <utility>

#include "compression.hpp"
#include "proprio/core/error.hpp"
#include "record.hpp"

namespace proprio::bag {

namespace {

constexpr std::string_view kMagic = "#ROSBAG V2.0\n";
constexpr uint8_t kOpMessageData = 0x02;
constexpr uint8_t kOpBagHeader = 0x03;
constexpr uint8_t kOpIndexData = 0x04;
constexpr uint8_t kOpChunk = 0x05;
constexpr uint8_t kOpChunkInfo = 0x06;
constexpr uint8_t kOpConnection = 0x07;

}  // namespace

namespace detail {

int positionLine(uint64_t offset) { return offset <= static_cast<uint64_t>(INT_MAX) ? static_cast<int>(offset) : 0; }

[[noreturn]] void failAt(ErrorKind kind, const std::string& file, uint64_t offset, const std::string& msg) {
  throw InputError(kind, file, positionLine(offset), 0, "at byte offset " + std::to_string(offset) + ": " + msg);
}

std::vector<HeaderField> parseHeader(std::span<const uint8_t> bytes, const Where& where) {
  std::vector<HeaderField> fields;
  size_t pos = 0;
  while (pos < bytes.size()) {
    if (bytes.size() - pos < 4) where.fail(ErrorKind::kBadRecord, pos, "record header ends inside a field length");
    uint32_t len;
    std::memcpy(&len, bytes.data() + pos, 4);
    if (len > bytes.size() - pos - 4)
      where.fail(ErrorKind::kBadRecord, pos, "record header field of " + std::to_string(len) + " bytes overruns the " +
                                                 std::to_string(bytes.size()) + "-byte header");
    const std::span<const uint8_t> f = bytes.subspan(pos + 4, len);
    const auto eq = std::find(f.begin(), f.end(), uint8_t{'='});
    if (eq == f.end()) where.fail(ErrorKind::kBadRecord, pos, "record header field without '='");
    const size_t name_len = static_cast<size_t>(eq - f.begin());
    fields.push_back({std::string_view(reinterpret_cast<const char*>(f.data()), name_len), f.subspan(name_len + 1)});
    pos += 4 + len;
  }
  return fields;
}

const HeaderField* findField(const std::vector<HeaderField>& fields, std::string_view name) {
  for (const auto& f : fields)
    if (f.name == name) return &f;
  return nullptr;
}

std::span<const uint8_t> requireField(const std::vector<HeaderField>& fields, std::string_view name, size_t size,
                                      const Where& where, std::string_view record) {
  const HeaderField* f = findField(fields, name);
  if (f == nullptr) {
    std::string have;
    for (const auto& g : fields) have += (have.empty() ? "" : ", ") + std::string(g.name);
    where.fail(ErrorKind::kBadRecord, 0,
               std::string(record) + " record without the header field '" + std::string(name) + "' (fields: " + have + ")");
  }
  if (size != 0 && f->value.size() != size)
    where.fail(ErrorKind::kBadRecord, 0,
               "header field '" + std::string(name) + "' of the " + std::string(record) + " record has " +
                   std::to_string(f->value.size()) + " bytes, expected " + std::to_string(size));
  return f->value;
}

uint8_t fieldOp(const std::vector<HeaderField>& fields, const Where& where) {
  return requireField(fields, "op", 1, where, "a")[0];
}

uint32_t u32(std::span<const uint8_t> b) {
  uint32_t v;
  std::memcpy(&v, b.data(), 4);
  return v;
}
uint64_t u64(std::span<const uint8_t> b) {
  uint64_t v;
  std::memcpy(&v, b.data(), 8);
  return v;
}
Time time(std::span<const uint8_t> b) { return {u32(b.first(4)), u32(b.subspan(4, 4))}; }
std::string str(std::span<const uint8_t> b) { return std::string(reinterpret_cast<const char*>(b.data()), b.size()); }

std::optional<MemoryRecord> nextRecord(std::span<const uint8_t> bytes, size_t pos, const Where& where) {
  if (pos == bytes.size()) return std::nullopt;
  if (bytes.size() - pos < 4) where.fail(ErrorKind::kBadRecord, pos, "record ends inside its header length");
  const uint32_t header_len = u32(bytes.subspan(pos, 4));
  if (header_len > bytes.size() - pos - 4)
    where.fail(ErrorKind::kBadRecord, pos, "record header of " + std::to_string(header_len) + " bytes overruns the data");
  const size_t data_len_at = pos + 4 + header_len;
  if (bytes.size() - data_len_at < 4) where.fail(ErrorKind::kBadRecord, pos, "record ends inside its data length");
  const uint32_t data_len = u32(bytes.subspan(data_len_at, 4));
  if (data_len > bytes.size() - data_len_at - 4)
    where.fail(ErrorKind::kBadRecord, pos, "record data of " + std::to_string(data_len) + " bytes overruns the data");
  MemoryRecord r;
  r.offset = pos;
  r.header = bytes.subspan(pos + 4, header_len);
  r.data = bytes.subspan(data_len_at + 4, data_len);
  r.end = data_len_at + 4 + data_len;
  return r;
}

}  // namespace detail

using namespace detail;

namespace {

// A record in the file: its header bytes read, its data located.
struct FileRecord {
  uint64_t offset = 0;
  std::vector<uint8_t> header;
  uint64_t data_offset = 0;
  uint64_t data_size = 0;
  uint64_t end() const { return data_offset + data_size; }
};

}  // namespace

BagReader::BagReader(std::string path, BagOptions options) : path_(std::move(path)), options_(options) {
  fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw InputError(ErrorKind::kIo, path_, 0, 0, std::string("cannot open the bag: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw InputError(ErrorKind::kIo, path_, 0, 0, "not a regular file");
  }
  file_size_ = static_cast<uint64_t>(st.st_size);
  try {
    char magic[kMagic.size()] = {};
    const size_t n = static_cast<size_t>(std::min<uint64_t>(file_size_, kMagic.size()));
    readAt(0, magic, n, "magic");
    const std::string_view got(magic, n);
    if (got != kMagic) {
      if (got.substr(0, 9) == "#ROSBAG V" && n == kMagic.size())
        failAt(ErrorKind::kUnsupportedVersion, path_, 0,
               "ROS bag version " + std::string(got.substr(9, 3)) + ": only version 2.0 is read");
      if (kMagic.substr(0, n) == got)
        failAt(ErrorKind::kTruncated, path_, 0, "the file ends inside the bag magic (" + std::to_string(n) + " bytes)");
      failAt(ErrorKind::kNotABag, path_, 0, "not a ROS bag: the file does not start with '#ROSBAG V2.0\\n'");
    }
    // The bag header record follows the magic (padded to 4096 bytes by its data).
    const Where where{path_, kMagic.size(), "bag header"};
    uint8_t lens[4];
    readAt(kMagic.size(), lens, 4, "bag header length");
    const uint32_t header_len = u32(lens);
    if (header_len > file_size_ - kMagic.size() - 4)
      failAt(ErrorKind::kTruncated, path_, kMagic.size(), "the file ends inside the bag header");
    std::vector<uint8_t> header(header_len);
    readAt(kMagic.size() + 4, header.data(), header_len, "bag header");
    const auto fields = parseHeader(header, where);
    if (fieldOp(fields, where) != kOpBagHeader)
      where.fail(ErrorKind::kBadRecord, 0, "the first record is not a bag header (op 0x03)");
    index_pos_ = u64(requireField(fields, "index_pos", 8, where, "bag header"));
    const uint32_t connection_count = u32(requireField(fields, "conn_count", 4, where, "bag header"));
    const uint32_t chunk_count = u32(requireField(fields, "chunk_count", 4, where, "bag header"));
    if (index_pos_ == 0)
      failAt(ErrorKind::kBadRecord, path_, kMagic.size(),
             "the bag has no index (index_pos 0: it was not closed; `rosbag reindex` writes one)");
    if (index_pos_ >= file_size_ || index_pos_ < kMagic.size() + 4 + header_len)
      failAt(ErrorKind::kTruncated, path_, kMagic.size(),
             "the bag header puts the index at byte offset " + std::to_string(index_pos_) + ", the file has " +
                 std::to_string(file_size_) + " bytes (truncated bag; `rosbag reindex` may repair it)");
    readIndex(connection_count, chunk_count);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

BagReader::~BagReader() {
  if (fd_ >= 0) ::close(fd_);
}

BagReader::BagReader(BagReader&& other) noexcept
    : path_(std::move(other.path_)),
      options_(other.options_),
      fd_(std::exchange(other.fd_, -1)),
      file_size_(other.file_size_),
      index_pos_(other.index_pos_),
      connections_(std::move(other.connections_)),
      chunks_(std::move(other.chunks_)),
      chunk_entries_(std::move(other.chunk_entries_)) {}

BagReader& BagReader::operator=(BagReader&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    options_ = other.options_;
    fd_ = std::exchange(other.fd_, -1);
    file_size_ = other.file_size_;
    index_pos_ = other.index_pos_;
    connections_ = std::move(other.connections_);
    chunks_ = std::move(other.chunks_);
    chunk_entries_ = std::move(other.chunk_entries_);
  }
  return *this;
}

void BagReader::readAt(uint64_t offset, void* out, uint64_t size, const char* what) const {
  if (offset > file_size_ || size > file_size_ - offset)
    failAt(ErrorKind::kTruncated, path_, offset,
           std::string("truncated bag: the file (") + std::to_string(file_size_) + " bytes) ends inside the " + what);
  auto* p = static_cast<uint8_t*>(out);
  uint64_t done = 0;
  while (done < size) {
    const ssize_t n = ::pread(fd_, p + done, static_cast<size_t>(size - done), static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) failAt(ErrorKind::kIo, path_, offset + done, std::string("read error: ") + std::strerror(errno));
    if (n == 0) failAt(ErrorKind::kTruncated, path_, offset + done, std::string("the file ends inside the ") + what);
    done += static_cast<uint64_t>(n);
  }
}

namespace {

using ReadFn = std::function<void(uint64_t, void*, uint64_t, const char*)>;

// The record at `offset`: its header read, its data located (and checked to lie in the file).
FileRecord readFileRecord(const std::string& path, uint64_t offset, uint64_t file_size, const ReadFn& read) {
  FileRecord r;
  r.offset = offset;
  uint8_t len[4];
  read(offset, len, 4, "record header length");
  const uint32_t header_len = u32(len);
  if (header_len > file_size - offset - 4)
    failAt(ErrorKind::kTruncated, path, offset,
           "truncated bag: the file ends inside a record header of " + std::to_string(header_len) + " bytes");
  r.header.resize(header_len);
  read(offset + 4, r.header.data(), header_len, "record header");
  read(offset + 4 + header_len, len, 4, "record data length");
  r.data_offset = offset + 8 + header_len;
  r.data_size = u32(len);
  if (r.data_size > file_size - r.data_offset)
    failAt(ErrorKind::kTruncated, path, offset,
           "truncated bag: the file ends inside the record's data (" + std::to_string(r.data_size) + " bytes from byte offset " +
               std::to_string(r.data_offset) + ", the file has " + std::to_string(file_size) + ")");
  return r;
}

Connection parseConnection(const std::vector<HeaderField>& header, std::span<const uint8_t> data, const Where& where) {
  Connection c;
  c.id = u32(requireField(header, "conn", 4, where, "connection"));
  c.topic = str(requireField(header, "topic", 0, where, "connection"));
  const Where inner{where.file, where.base, "connection data"};
  const auto fields = parseHeader(data, inner);
  c.type = str(requireField(fields, "type", 0, inner, "connection data of a"));
  c.md5sum = str(requireField(fields, "md5sum", 0, inner, "connection data of a"));
  c.message_definition = str(requireField(fields, "message_definition", 0, inner, "connection data of a"));
  if (const HeaderField* f = findField(fields, "callerid")) c.callerid = str(f->value);
  if (const HeaderField* f = findField(fields, "latching")) c.latching = str(f->value) == "1";
  return c;
}

}  // namespace

void BagReader::readIndex(uint32_t connection_count, uint32_t chunk_count) {
  const auto read = [this](uint64_t o, void* p, uint64_t n, const char* what) { readAt(o, p, n, what); };
  uint64_t offset = index_pos_;
  struct Info {
    ChunkSummary summary;
    ChunkEntry entry;
  };
  std::vector<Info> infos;
  while (offset < file_size_) {
    const FileRecord r = readFileRecord(path_, offset, file_size_, read);
    const Where where{path_, offset, "index record"};
    const auto header = parseHeader(r.header, where);
    const uint8_t op = fieldOp(header, where);
    if (op == kOpConnection) {
      std::vector<uint8_t> data(r.data_size);
      readAt(r.data_offset, data.data(), r.data_size, "connection record");
      Connection c = parseConnection(header, data, Where{path_, offset, "connection record"});
      if (connectionById(c.id) != nullptr)
        failAt(ErrorKind::kBadRecord, path_, offset, "connection " + std::to_string(c.id) + " defined twice in the index");
      connections_.push_back(std::move(c));
      std::sort(connections_.begin(), connections_.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
    } else if (op == kOpChunkInfo) {
      const Where w{path_, offset, "chunk info"};
      const uint32_t ver = u32(requireField(header, "ver", 4, w, "chunk info"));
      if (ver != 1) failAt(ErrorKind::kUnsupportedVersion, path_, offset, "chunk info version " + std::to_string(ver) + " (only 1 is read)");
      Info info;
      info.summary.position = u64(requireField(header, "chunk_pos", 8, w, "chunk info"));
      info.summary.start = time(requireField(header, "start_time", 8, w, "chunk info"));
      info.summary.end = time(requireField(header, "end_time", 8, w, "chunk info"));
      const uint32_t count = u32(requireField(header, "count", 4, w, "chunk info"));
      if (uint64_t{count} * 8 != r.data_size)
        failAt(ErrorKind::kBadRecord, path_, offset,
               "chunk info lists " + std::to_string(count) + " connections in " + std::to_string(r.data_size) +
                   " bytes (expected 8 bytes each)");
      std::vector<uint8_t> data(r.data_size);
      readAt(r.data_offset, data.data(), r.data_size, "chunk info record");
      for (uint32_t k = 0; k < count; ++k) {
        const std::span<const uint8_t> e(data.data() + 8 * k, 8);
        info.entry.counts.emplace_back(u32(e.first(4)), u32(e.subspan(4, 4)));
        info.summary.message_count += u32(e.subspan(4, 4));
      }
      infos.push_back(std::move(info));
    } else {
      failAt(ErrorKind::kBadRecord, path_, offset,
             "unexpected record (op 0x0" + std::to_string(op) + ") in the index: expected connection (0x07) or chunk info (0x06)");
    }
    offset = r.end();
  }
  if (connections_.size() != connection_count)
    failAt(ErrorKind::kTruncated, path_, index_pos_,
           "the bag header announces " + std::to_string(connection_count) + " connections, the index holds " +
               std::to_string(connections_.size()));
  if (infos.size() != chunk_count)
    failAt(ErrorKind::kTruncated, path_, index_pos_,
           "the bag header announces " + std::to_string(chunk_count) + " chunks, the index holds " + std::to_string(infos.size()));
  std::vector<char> spans_seen(connections_.size(), 0);
  for (auto& info : infos) {
    for (const auto& [id, n] : info.entry.counts) {
      Connection* c = const_cast<Connection*>(connectionById(id));
      if (c == nullptr)
        failAt(ErrorKind::kBadRecord, path_, info.summary.position,
               "the chunk info of this chunk names connection " + std::to_string(id) + ", which the index does not define");
      c->message_count += n;
    }
    chunks_.push_back(info.summary);
    chunk_entries_.push_back(std::move(info.entry));
    readChunkHeader(chunks_.size() - 1, spans_seen);
  }
}

void BagReader::readChunkHeader(size_t k, std::vector<char>& spans_seen) {
  ChunkSummary& c = chunks_[k];
  if (c.position >= index_pos_ || c.position < kMagic.size())
    failAt(ErrorKind::kBadRecord, path_, c.position, "a chunk info points to a chunk outside the data section");
  const auto read = [this](uint64_t o, void* p, uint64_t n, const char* what) { readAt(o, p, n, what); };
  const FileRecord r = readFileRecord(path_, c.position, file_size_, read);
  const Where where{path_, c.position, "chunk"};
  const auto header = parseHeader(r.header, where);
  if (fieldOp(header, where) != kOpChunk)
    failAt(ErrorKind::kBadRecord, path_, c.position, "a chunk info points to a record that is not a chunk (op 0x05)");
  c.compression = str(requireField(header, "compression", 0, where, "chunk"));
  c.uncompressed_size = u32(requireField(header, "size", 4, where, "chunk"));
  c.compressed_size = r.data_size;
  if (!knownCompression(c.compression))
    failAt(ErrorKind::kUnsupportedCompression, path_, c.position,
           "chunk compressed with '" + c.compression + "': only none, bz2 and lz4 are read");
  if (c.uncompressed_size > options_.max_chunk_bytes)
    failAt(ErrorKind::kBadRecord, path_, c.position,
           "chunk of " + std::to_string(c.uncompressed_size) + " bytes uncompressed, more than BagOptions::max_chunk_bytes (" +
               std::to_string(options_.max_chunk_bytes) + ")");
  if (r.end() > index_pos_) failAt(ErrorKind::kBadRecord, path_, c.position, "the chunk overlaps the index");
  chunk_entries_[k].data_offset = r.data_offset;

  // The index data records behind the chunk: per connection, the times of its messages in it.
  uint64_t offset = r.end();
  uint64_t indexed = 0;
  while (offset < index_pos_) {
    const FileRecord ir = readFileRecord(path_, offset, index_pos_, read);
    const Where w{path_, offset, "index data"};
    const auto h = parseHeader(ir.header, w);
    if (fieldOp(h, w) != kOpIndexData) break;  // the next chunk
    const uint32_t ver = u32(requireField(h, "ver", 4, w, "index data"));
    if (ver != 1) failAt(ErrorKind::kUnsupportedVersion, path_, offset, "index data version " + std::to_string(ver) + " (only 1 is read)");
    const uint32_t id = u32(requireField(h, "conn", 4, w, "index data"));
    const uint32_t count = u32(requireField(h, "count", 4, w, "index data"));
    if (uint64_t{count} * 12 != ir.data_size)
      failAt(ErrorKind::kBadRecord, path_, offset,
             "index data lists " + std::to_string(count) + " messages in " + std::to_string(ir.data_size) +
                 " bytes (expected 12 bytes each)");
    Connection* conn = const_cast<Connection*>(connectionById(id));
    if (conn == nullptr)
      failAt(ErrorKind::kBadRecord, path_, offset, "index data of connection " + std::to_string(id) + ", which the index does not define");
    std::vector<uint8_t> data(ir.data_size);
    readAt(ir.data_offset, data.data(), data.size(), "index data");
    for (uint32_t e = 0; e < count; ++e) {
      const Time t = time(std::span<const uint8_t>(data.data() + 12 * e, 8));
      char& seen = spans_seen[static_cast<size_t>(conn - connections_.data())];
      const bool first = seen == 0;
      seen = 1;
      if (first || t < conn->start) conn->start = t;
      if (first || t > conn->end) conn->end = t;
    }
    indexed += count;
    offset = ir.end();
  }
  if (indexed != c.message_count)
    failAt(ErrorKind::kBadRecord, path_, c.position,
           "the chunk info counts " + std::to_string(c.message_count) + " messages in this chunk, its index data records " +
               std::to_string(indexed));
}

const Connection* BagReader::connectionById(uint32_t id) const {
  const auto it = std::lower_bound(connections_.begin(), connections_.end(), id, [](const Connection& c, uint32_t v) { return c.id < v; });
  return it != connections_.end() && it->id == id ? &*it : nullptr;
}

std::vector<const Connection*> BagReader::connectionsOnTopic(std::string_view topic) const {
  std::vector<const Connection*> out;
  for (const auto& c : connections_)
    if (c.topic == topic) out.push_back(&c);
  return out;
}

std::vector<std::string> BagReader::topics() const {
  std::set<std::string> s;
  for (const auto& c : connections_) s.insert(c.topic);
  return {s.begin(), s.end()};
}

uint64_t BagReader::messageCount() const {
  uint64_t n = 0;
  for (const auto& c : chunks_) n += c.message_count;
  return n;
}

Time BagReader::startTime() const {
  std::optional<Time> t;
  for (const auto& c : chunks_)
    if (c.message_count > 0 && (!t || c.start < *t)) t = c.start;
  return t.value_or(Time{});
}

Time BagReader::endTime() const {
  std::optional<Time> t;
  for (const auto& c : chunks_)
    if (c.message_count > 0 && (!t || c.end > *t)) t = c.end;
  return t.value_or(Time{});
}

void BagReader::forEachMessage(const std::vector<std::string>& topics,
                               const std::function<void(const MessageRef&)>& visit) const {
  // The selected connections, as a flag per connection index.
  std::vector<char> selected(connections_.size(), topics.empty() ? 1 : 0);
  for (const auto& topic : topics) {
    bool found = false;
    for (size_t k = 0; k < connections_.size(); ++k)
      if (connections_[k].topic == topic) selected[k] = 1, found = true;
    if (!found) {
      std::string have;
      for (const auto& t : this->topics()) have += (have.empty() ? "" : ", ") + t;
      throw InputError(ErrorKind::kBadValue, path_, 0, 0,
                       "topic '" + topic + "' is not in the bag (topics: " + (have.empty() ? "none" : have) + ")");
    }
  }
  const auto index_of = [this](uint32_t id) -> long {
    const Connection* c = connectionById(id);
    return c == nullptr ? -1 : c - connections_.data();
  };
  // Chunks holding selected messages, by start time.
  std::vector<size_t> order;
  for (size_t k = 0; k < chunks_.size(); ++k) {
    bool any = false;
    for (const auto& [id, n] : chunk_entries_[k].counts) {
      const long i = index_of(id);
      any = any || (n > 0 && i >= 0 && selected[static_cast<size_t>(i)]);
    }
    if (any) order.push_back(k);
  }
  std::stable_sort(order.begin(), order.end(), [this](size_t a, size_t b) { return chunks_[a].start < chunks_[b].start; });

  struct Pending {
    Time time;
    const Connection* connection;
    std::shared_ptr<const uint8_t[]> chunk;
    const uint8_t* data;
    size_t size;
  };
  std::vector<Pending> pending;
  std::vector<uint8_t> compressed;
  for (size_t o = 0; o < order.size(); ++o) {
    const size_t k = order[o];
    const ChunkSummary& c = chunks_[k];
    if (c.compression == "none" && c.compressed_size != c.uncompressed_size)
      failAt(ErrorKind::kBadRecord, path_, c.position,
             "uncompressed chunk of " + std::to_string(c.compressed_size) + " bytes, its size field says " +
                 std::to_string(c.uncompressed_size));
    std::shared_ptr<uint8_t[]> buffer(new uint8_t[std::max<uint64_t>(c.uncompressed_size, 1)]);
    const std::span<uint8_t> out(buffer.get(), static_cast<size_t>(c.uncompressed_size));
    if (c.compression == "none") {
      readAt(chunk_entries_[k].data_offset, out.data(), out.size(), "chunk data");
    } else {
      compressed.resize(static_cast<size_t>(c.compressed_size));
      readAt(chunk_entries_[k].data_offset, compressed.data(), compressed.size(), "chunk data");
      const std::string err = decompress(c.compression, compressed, out);
      if (!err.empty()) failAt(ErrorKind::kBadRecord, path_, c.position, c.compression + " chunk: " + err);
    }
    const Where where{path_, c.position, "chunk", true};
    size_t pos = 0;
    uint64_t count = 0;
    const size_t first_new = pending.size();
    while (const auto rec = nextRecord(out, pos, where)) {
      const auto header = parseHeader(rec->header, Where{path_, c.position, "chunk", true, rec->offset});
      const Where rw{path_, c.position, "chunk", true, rec->offset};
      const uint8_t op = fieldOp(header, rw);
      if (op == kOpMessageData) {
        const uint32_t id = u32(requireField(header, "conn", 4, rw, "message data"));
        const Time t = time(requireField(header, "time", 8, rw, "message data"));
        const long i = index_of(id);
        if (i < 0) rw.fail(ErrorKind::kBadRecord, 0, "message on connection " + std::to_string(id) + ", which the index does not define");
        if (t < c.start || t > c.end)
          rw.fail(ErrorKind::kBadRecord, 0, "message time " + std::to_string(t.toSec()) + " outside the chunk info's span [" +
                                                std::to_string(c.start.toSec()) + ", " + std::to_string(c.end.toSec()) + "]");
        ++count;
        if (selected[static_cast<size_t>(i)])
          pending.push_back({t, &connections_[static_cast<size_t>(i)], buffer, rec->data.data(), rec->data.size()});
      } else if (op == kOpConnection) {
        // A copy of an index connection record: checked, not used.
        const Connection copy = parseConnection(header, rec->data, rw);
        const Connection* known = connectionById(copy.id);
        if (known == nullptr || known->topic != copy.topic || known->type != copy.type)
          rw.fail(ErrorKind::kBadRecord, 0, "connection record " + std::to_string(copy.id) + " (" + copy.topic +
                                                ") differs from the index's");
      } else {
        rw.fail(ErrorKind::kBadRecord, 0, "unexpected record (op " + std::to_string(op) + ") inside a chunk");
      }
      pos = rec->end;
    }
    if (count != c.message_count)
      failAt(ErrorKind::kBadRecord, path_, c.position,
             "the index counts " + std::to_string(c.message_count) + " messages in this chunk, it holds " + std::to_string(count));
    const auto by_time = [](const Pending& a, const Pending& b) { return a.time < b.time; };
    if (!std::is_sorted(pending.begin(), pending.end(), by_time)) {
      if (std::is_sorted(pending.begin() + static_cast<long>(first_new), pending.end(), by_time))
        std::inplace_merge(pending.begin(), pending.begin() + static_cast<long>(first_new), pending.end(), by_time);
      else
        std::stable_sort(pending.begin(), pending.end(), by_time);
    }
    // Everything before the next chunk's start time is final.
    const bool last = o + 1 == order.size();
    size_t emit = pending.size();
    if (!last) {
      const Time bound = chunks_[order[o + 1]].start;
      emit = static_cast<size_t>(std::upper_bound(pending.begin(), pending.end(), bound,
                                                  [](const Time& t, const Pending& p) { return t < p.time; }) -
                                 pending.begin());
    }
    for (size_t e = 0; e < emit; ++e) {
      const Pending& p = pending[e];
      visit(MessageRef{p.connection, p.time, std::span<const uint8_t>(p.data, p.size)});
    }
    pending.erase(pending.begin(), pending.begin() + static_cast<long>(emit));
  }
}

}  // namespace proprio::bag

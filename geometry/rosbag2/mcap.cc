#include "geometry/rosbag2/mcap.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace p4d::rosbag2 {
namespace {

constexpr uint8_t kMagic[] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
constexpr size_t kMagicBytes = sizeof(kMagic);
constexpr size_t kRecordPrefixBytes = 1 + 8;  // opcode, content length
// The footer record's content: summary_start, summary_offset_start (uint64), summary_crc (uint32).
constexpr size_t kFooterContentBytes = 8 + 8 + 4;

enum Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kDataEnd = 0x0F,
};

std::string Hex(uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof(text), "0x%08x", value);
  return text;
}

// Little-endian fields of one record's content; InputError naming `where` for a field beyond the record.
class Fields {
 public:
  Fields(const uint8_t* data, uint64_t size, std::string where) : data_(data), size_(size), where_(std::move(where)) {}
  template <typename T>
  T Get(const char* field) {
    T value = 0;
    std::memcpy(&value, Take(sizeof(T), field), sizeof(T));  // MCAP is little-endian, as the hosts P4D runs on
    return value;
  }
  std::string String(const char* field) {
    const uint32_t length = Get<uint32_t>(field);
    return std::string(reinterpret_cast<const char*>(Take(length, field)), length);
  }
  const uint8_t* Take(uint64_t bytes, const char* field) {
    if (bytes > size_ - offset_) {
      throw InputError(where_, std::string("field ") + field, std::to_string(bytes) + " bytes",
                       std::to_string(size_ - offset_) + " left in the record (cut short)");
    }
    const uint8_t* p = data_ + offset_;
    offset_ += bytes;
    return p;
  }
  uint64_t left() const { return size_ - offset_; }
  const uint8_t* here() const { return data_ + offset_; }

 private:
  const uint8_t* data_;
  uint64_t size_, offset_ = 0;
  std::string where_;
};

struct ChunkHeader {
  uint64_t start_ns = 0, end_ns = 0, uncompressed_size = 0;
  uint32_t uncompressed_crc = 0;
  std::string compression;
  const uint8_t* records = nullptr;
  uint64_t records_size = 0;
};

ChunkHeader ParseChunk(const uint8_t* content, uint64_t length, const std::string& where) {
  Fields f(content, length, where);
  ChunkHeader h;
  h.start_ns = f.Get<uint64_t>("message_start_time");
  h.end_ns = f.Get<uint64_t>("message_end_time");
  h.uncompressed_size = f.Get<uint64_t>("uncompressed_size");
  h.uncompressed_crc = f.Get<uint32_t>("uncompressed_crc");
  h.compression = f.String("compression");
  h.records_size = f.Get<uint64_t>("records length");
  h.records = f.Take(h.records_size, "records");
  return h;
}

void Lz4Decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size, const std::string& where) {
  LZ4F_dctx* context = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&context, LZ4F_VERSION))) throw std::bad_alloc();
  size_t in_pos = 0, out_pos = 0;
  std::string error;
  while (true) {
    size_t out_n = out_size - out_pos, in_n = in_size - in_pos;
    const size_t hint = LZ4F_decompress(context, out + out_pos, &out_n, in + in_pos, &in_n, nullptr);
    if (LZ4F_isError(hint)) {
      error = LZ4F_getErrorName(hint);
      break;
    }
    in_pos += in_n;
    out_pos += out_n;
    if (hint == 0) break;
    if (in_n == 0 && out_n == 0) {
      error = in_pos == in_size ? "the lz4 frame ends early (truncated)" : "more data than uncompressed_size";
      break;
    }
  }
  LZ4F_freeDecompressionContext(context);
  if (!error.empty()) throw InputError(where, "lz4 records", "a complete lz4 frame", error);
  if (out_pos != out_size) {
    throw InputError(where, "uncompressed_size", std::to_string(out_size) + " bytes",
                     std::to_string(out_pos) + " decompressed");
  }
}

// The chunk's records, decompressed into `out` (its CRC checked when not 0).
void Decompress(const ChunkHeader& h, const std::string& where, std::string* out) {
  // The size is checked against what the compressed bytes can hold before anything is allocated (a zstd frame's
  // own content size is the file's word too).
  constexpr uint64_t kLz4MaxRatio = 255;  // an lz4 sequence expands at most ~255-fold
  uint64_t possible = h.records_size;
  if (h.compression == "zstd") {
    const unsigned long long frame = ZSTD_getFrameContentSize(h.records, h.records_size);
    possible = frame == ZSTD_CONTENTSIZE_ERROR ? 0 : frame == ZSTD_CONTENTSIZE_UNKNOWN ? h.uncompressed_size : frame;
    possible = std::min<uint64_t>(possible, MaxZstdContentBytes(h.records_size));
  } else if (h.compression == "lz4") {
    possible = h.records_size * kLz4MaxRatio;
  }
  if (h.uncompressed_size > possible) {
    throw InputError(where, "uncompressed_size",
                     "at most " + std::to_string(possible) + " bytes (what its " + std::to_string(h.records_size) +
                         " " + (h.compression.empty() ? "uncompressed" : h.compression) + " bytes hold)",
                     std::to_string(h.uncompressed_size));
  }
  out->resize(h.uncompressed_size);
  uint8_t* dst = reinterpret_cast<uint8_t*>(out->data());
  if (h.compression.empty()) {
    if (h.records_size != h.uncompressed_size) {
      throw InputError(where, "uncompressed_size", std::to_string(h.uncompressed_size) + " bytes (uncompressed)",
                       std::to_string(h.records_size));
    }
    std::memcpy(dst, h.records, h.records_size);
  } else if (h.compression == "zstd") {
    const size_t n = ZSTD_decompress(dst, h.uncompressed_size, h.records, h.records_size);
    if (ZSTD_isError(n)) throw InputError(where, "zstd records", "a complete zstd frame", ZSTD_getErrorName(n));
    if (n != h.uncompressed_size) {
      throw InputError(where, "uncompressed_size", std::to_string(h.uncompressed_size) + " bytes",
                       std::to_string(n) + " decompressed");
    }
  } else if (h.compression == "lz4") {
    Lz4Decompress(h.records, h.records_size, dst, h.uncompressed_size, where);
  } else {
    throw InputError(where, "compression", "none, zstd or lz4", "'" + h.compression + "'");
  }
  if (h.uncompressed_crc != 0) {
    const uint32_t crc = Crc32(dst, h.uncompressed_size);
    if (crc != h.uncompressed_crc) {
      throw InputError(where, "uncompressed_crc", Hex(h.uncompressed_crc) + " (the chunk's)",
                       Hex(crc) + " (the records are damaged)");
    }
  }
}

// Calls visit(opcode, content, length, offset) for each record of `size` bytes at `data`; false from visit stops.
// A record cut short throws, naming `where`.
template <typename Visit>
void ForEachRecord(const uint8_t* data, uint64_t size, const std::string& where, Visit&& visit) {
  uint64_t offset = 0;
  while (offset < size) {
    if (size - offset < kRecordPrefixBytes) {
      throw InputError(where, "record at byte " + std::to_string(offset), "an opcode and a length",
                       std::to_string(size - offset) + " bytes (cut short)");
    }
    const uint8_t opcode = data[offset];
    uint64_t length = 0;
    std::memcpy(&length, data + offset + 1, sizeof(length));
    if (length > size - offset - kRecordPrefixBytes) {
      throw InputError(where, "record at byte " + std::to_string(offset), std::to_string(length) + " bytes",
                       std::to_string(size - offset - kRecordPrefixBytes) + " (cut short)");
    }
    if (!visit(opcode, data + offset + kRecordPrefixBytes, length, offset)) return;
    offset += kRecordPrefixBytes + length;
  }
}

struct MessageHeader {
  uint16_t channel_id = 0;
  uint64_t log_time_ns = 0;
  const uint8_t* data = nullptr;
  size_t size = 0;
};

MessageHeader ParseMessage(const uint8_t* content, uint64_t length, const std::string& where) {
  Fields f(content, length, where);
  MessageHeader m;
  m.channel_id = f.Get<uint16_t>("channel_id");
  f.Get<uint32_t>("sequence");
  m.log_time_ns = f.Get<uint64_t>("log_time");
  f.Get<uint64_t>("publish_time");
  m.size = f.left();
  m.data = f.here();
  return m;
}

void PutRecord(std::string* out, uint8_t opcode, const std::string& content) {
  out->push_back(static_cast<char>(opcode));
  const uint64_t length = content.size();
  out->append(reinterpret_cast<const char*>(&length), sizeof(length));
  out->append(content);
}

template <typename T>
void Put(std::string* out, T value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

void PutString(std::string* out, const std::string& value) {
  Put<uint32_t>(out, static_cast<uint32_t>(value.size()));
  out->append(value);
}

}  // namespace

uint32_t Crc32(const uint8_t* data, size_t size) {
  uLong crc = crc32(0L, Z_NULL, 0);
  constexpr size_t kStep = 1u << 30;  // zlib takes a uInt length
  for (size_t done = 0; done < size; done += kStep) {
    crc = crc32(crc, data + done, static_cast<uInt>(std::min(kStep, size - done)));
  }
  return static_cast<uint32_t>(crc);
}

McapReader::McapReader(const std::string& path) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path, "file", "a readable MCAP file", std::strerror(errno));
  struct stat st;
  if (fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(kMagicBytes)) {
    ::close(fd);
    throw InputError(path, "magic", "an MCAP file (it starts with 0x89 MCAP0)", "a file of under 8 bytes");
  }
  size_ = static_cast<size_t>(st.st_size);
  void* mapped = mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (mapped == MAP_FAILED) throw InputError(path, "file", "a readable MCAP file", std::strerror(errno));
  data_ = static_cast<const uint8_t*>(mapped);
  try {
    if (std::memcmp(data_, kMagic, kMagicBytes) != 0) {
      throw InputError(path, "magic", "an MCAP file (it starts with 0x89 MCAP0)", "other bytes");
    }
    const size_t footer_at = size_ - kMagicBytes - kFooterContentBytes - kRecordPrefixBytes;
    const bool has_footer = size_ >= 2 * kMagicBytes + kFooterContentBytes + kRecordPrefixBytes &&
                            std::memcmp(data_ + size_ - kMagicBytes, kMagic, kMagicBytes) == 0 &&
                            data_[footer_at] == kFooter;
    uint64_t summary_start = 0, summary_offset_start = 0;
    if (has_footer) {
      Fields f(data_ + footer_at + kRecordPrefixBytes, kFooterContentBytes, path + ": footer");
      summary_start = f.Get<uint64_t>("summary_start");
      summary_offset_start = f.Get<uint64_t>("summary_offset_start");
      const uint32_t summary_crc = f.Get<uint32_t>("summary_crc");
      const bool ordered = summary_offset_start == 0 || (summary_start != 0 && summary_offset_start >= summary_start);
      if (summary_start > footer_at || summary_offset_start > footer_at || (summary_start != 0 && summary_start <
          kMagicBytes) || !ordered) {
        throw InputError(path, "footer", "summary_start and summary_offset_start in order within the file",
                         std::to_string(summary_start) + " and " + std::to_string(summary_offset_start));
      }
      if (summary_start != 0 && summary_crc != 0) {
        const size_t covered = footer_at + kRecordPrefixBytes + 2 * sizeof(uint64_t) - summary_start;
        const uint32_t crc = Crc32(data_ + summary_start, covered);
        if (crc != summary_crc) {
          throw InputError(path, "summary_crc", Hex(summary_crc) + " (the footer's)",
                           Hex(crc) + " (the summary is damaged)");
        }
      }
    }
    if (summary_start != 0) {
      ReadSummary(summary_start, summary_offset_start != 0 ? summary_offset_start : footer_at);
    }
    indexed_ = !blocks_.empty();
    if (!indexed_) {
      schemas_.clear();
      channels_.clear();
      counts_.clear();
      ScanDataSection();
    }
    CheckChannelSchemas();
    std::sort(blocks_.begin(), blocks_.end(), [](const Block& a, const Block& b) { return a.offset < b.offset; });
    NumberChunks();
  } catch (...) {
    munmap(const_cast<uint8_t*>(data_), size_);
    throw;
  }
}

McapReader::~McapReader() { munmap(const_cast<uint8_t*>(data_), size_); }

void McapReader::ReadSummary(uint64_t summary_start, uint64_t summary_end) {
  ForEachRecord(data_ + summary_start, summary_end - summary_start, path_ + ": summary",
                [&](uint8_t opcode, const uint8_t* content, uint64_t length, uint64_t offset) {
                  AddRecord(opcode, content, length, summary_start + offset, true);
                  return true;
                });
}

// The data section from after the magic: every record up to DataEnd or the end of the file.
void McapReader::ScanDataSection() {
  uint64_t offset = kMagicBytes;
  while (offset < size_) {
    uint64_t length = 0;
    if (size_ - offset >= kRecordPrefixBytes) std::memcpy(&length, data_ + offset + 1, sizeof(length));
    if (size_ - offset < kRecordPrefixBytes || length > size_ - offset - kRecordPrefixBytes) {
      cut_short_bytes_ = size_ - offset;  // the recording stopped inside this record: what it held is lost
      break;
    }
    const uint8_t opcode = data_[offset];
    if (opcode == kDataEnd || opcode == kFooter) break;
    AddRecord(opcode, data_ + offset + kRecordPrefixBytes, length, offset, false);
    offset += kRecordPrefixBytes + length;
  }
  NumberChunks();
  // Counts and channels inside chunks: each chunk read once (a recording without its summary).
  for (Block& block : blocks_) {
    if (!block.chunk) continue;
    const std::string where = ChunkWhere(block);
    const ChunkHeader h = ParseChunk(data_ + block.offset + kRecordPrefixBytes, block.length, where);
    std::string records;
    Decompress(h, where, &records);
    ForEachRecord(reinterpret_cast<const uint8_t*>(records.data()), records.size(), where,
                  [&](uint8_t opcode, const uint8_t* content, uint64_t length, uint64_t) {
                    if (opcode == kMessage) {
                      const MessageHeader m = ParseMessage(content, length, where);
                      ++counts_[m.channel_id];
                      block.channels.insert(m.channel_id);
                    } else if (opcode == kSchema || opcode == kChannel) {
                      AddRecord(opcode, content, length, block.offset, false);
                    }
                    return true;
                  });
  }
}

void McapReader::AddRecord(uint8_t opcode, const uint8_t* content, uint64_t length, uint64_t offset, bool in_summary) {
  const std::string where = path_ + ": record at byte " + std::to_string(offset);
  Fields f(content, length, where);
  if (opcode == kSchema) {
    const uint16_t id = f.Get<uint16_t>("schema id");
    std::string name = f.String("schema name");
    schemas_[id] = {std::move(name), f.String("schema encoding")};
  } else if (opcode == kChannel) {
    McapChannel c;
    c.id = f.Get<uint16_t>("channel id");
    c.schema_id = f.Get<uint16_t>("schema_id");
    c.topic = f.String("topic");
    c.message_encoding = f.String("message_encoding");
    channels_.emplace(c.id, c);
  } else if (opcode == kChunkIndex && in_summary) {
    Block b;
    b.chunk = true;
    b.start_ns = f.Get<uint64_t>("message_start_time");
    b.end_ns = f.Get<uint64_t>("message_end_time");
    b.offset = f.Get<uint64_t>("chunk_start_offset");
    const uint64_t chunk_length = f.Get<uint64_t>("chunk_length");
    const uint32_t index_bytes = f.Get<uint32_t>("message_index_offsets length");
    Fields index(f.Take(index_bytes, "message_index_offsets"), index_bytes, where);
    while (index.left() > 0) {
      b.channels.insert(index.Get<uint16_t>("message index channel"));
      index.Get<uint64_t>("message index offset");
    }
    if (b.offset > size_ || chunk_length > size_ - b.offset || chunk_length < kRecordPrefixBytes ||
        data_[b.offset] != kChunk) {
      throw InputError(path_, "chunk at byte " + std::to_string(b.offset),
                       "a chunk record of " + std::to_string(chunk_length) + " bytes (its chunk index)",
                       b.offset + chunk_length > size_ ? "the file ends before it (truncated)" : "another record");
    }
    b.length = chunk_length - kRecordPrefixBytes;
    f.Get<uint64_t>("message_index_length");
    compressions_.insert(f.String("compression"));
    blocks_.push_back(b);
  } else if (opcode == kStatistics && in_summary) {
    f.Get<uint64_t>("message_count");
    f.Get<uint16_t>("schema_count");
    for (const char* field : {"channel_count", "attachment_count", "metadata_count", "chunk_count"}) {
      f.Get<uint32_t>(field);
    }
    start_ns_ = f.Get<uint64_t>("message_start_time");
    end_ns_ = f.Get<uint64_t>("message_end_time");
    const uint32_t count_bytes = f.Get<uint32_t>("channel_message_counts length");
    Fields counts(f.Take(count_bytes, "channel_message_counts"), count_bytes, where);
    while (counts.left() > 0) {
      const uint16_t channel = counts.Get<uint16_t>("channel");
      counts_[channel] = counts.Get<uint64_t>("message count");
    }
  } else if (opcode == kChunk && !in_summary) {
    Block b;
    b.chunk = true;
    b.offset = offset;
    b.length = length;
    const ChunkHeader h = ParseChunk(content, length, where);
    b.start_ns = h.start_ns;
    b.end_ns = h.end_ns;
    compressions_.insert(h.compression);
    blocks_.push_back(b);
  } else if (opcode == kMessage && !in_summary) {
    const MessageHeader m = ParseMessage(content, length, where);
    Block b;
    b.offset = offset;
    b.length = length;
    b.start_ns = b.end_ns = m.log_time_ns;
    b.channels.insert(m.channel_id);
    ++counts_[m.channel_id];
    blocks_.push_back(b);
  }
  if (!in_summary && (opcode == kChunk || opcode == kMessage)) {
    const Block& b = blocks_.back();
    start_ns_ = blocks_.size() == 1 ? b.start_ns : std::min(start_ns_, b.start_ns);
    end_ns_ = std::max(end_ns_, b.end_ns);
  }
}

void McapReader::CheckChannelSchemas() {
  for (auto& [id, c] : channels_) {
    if (c.schema_id == 0) continue;
    const auto it = schemas_.find(c.schema_id);
    if (it == schemas_.end()) {
      throw InputError(path_, c.topic, "a channel whose schema " + std::to_string(c.schema_id) + " is in the file",
                       "no schema " + std::to_string(c.schema_id) + " (an unknown schema)");
    }
    c.schema_name = it->second.first;
    c.schema_encoding = it->second.second;
  }
}

void McapReader::NumberChunks() {
  int number = 0;
  for (Block& block : blocks_) block.number = block.chunk ? ++number : 0;
}

std::string McapReader::ChunkWhere(const Block& block) const {
  std::string topics;
  for (uint16_t id : block.channels) {
    const auto it = channels_.find(id);
    if (it != channels_.end()) topics += (topics.empty() ? "" : ", ") + it->second.topic;
  }
  return path_ + ": chunk " + std::to_string(block.number) + " (byte " + std::to_string(block.offset) +
         (topics.empty() ? "" : "; topics " + topics) + ")";
}

bool McapReader::VisitBlock(const Block& block, const std::set<uint16_t>& channel_ids, uint64_t at_ns, bool at,
                            const McapVisit& visit) const {
  const uint8_t* content = data_ + block.offset + kRecordPrefixBytes;
  const auto use = [&](const MessageHeader& m) {
    if (!channel_ids.count(m.channel_id) || (at && m.log_time_ns != at_ns)) return true;
    return visit({m.channel_id, m.log_time_ns, m.data, m.size});
  };
  if (!block.chunk) return use(ParseMessage(content, block.length, path_));
  const std::string where = ChunkWhere(block);
  if (!chunk_cache_valid_ || chunk_cache_offset_ != block.offset) {
    chunk_cache_valid_ = false;
    Decompress(ParseChunk(content, block.length, where), where, &chunk_cache_);
    chunk_cache_offset_ = block.offset;
    chunk_cache_valid_ = true;
  }
  bool go_on = true;
  ForEachRecord(reinterpret_cast<const uint8_t*>(chunk_cache_.data()), chunk_cache_.size(), where,
                [&](uint8_t opcode, const uint8_t* record, uint64_t length, uint64_t) {
                  if (opcode == kMessage) go_on = use(ParseMessage(record, length, where));
                  return go_on;
                });
  return go_on;
}

void McapReader::Read(const std::set<uint16_t>& channel_ids, const McapVisit& visit) const {
  for (const Block& block : blocks_) {
    bool wanted = block.channels.empty();
    for (uint16_t id : block.channels) wanted = wanted || channel_ids.count(id) > 0;
    if (wanted && !VisitBlock(block, channel_ids, 0, false, visit)) return;
  }
}

void McapReader::ReadAt(uint16_t channel_id, uint64_t log_time_ns, const McapVisit& visit) const {
  for (const Block& block : blocks_) {
    if (log_time_ns < block.start_ns || log_time_ns > block.end_ns) continue;
    if (!block.channels.empty() && !block.channels.count(channel_id)) continue;
    if (!VisitBlock(block, {channel_id}, log_time_ns, true, visit)) return;
  }
}

McapWriter::McapWriter(std::string path, std::string compression, uint64_t chunk_bytes, bool summary)
    : path_(std::move(path)), compression_(std::move(compression)), chunk_bytes_(chunk_bytes), summary_(summary) {
  P4D_CHECK(compression_.empty() || compression_ == "zstd" || compression_ == "lz4", "MCAP compression " + compression_);
  file_.assign(reinterpret_cast<const char*>(kMagic), kMagicBytes);
  std::string header;
  PutString(&header, "ros2");
  PutString(&header, "p4d");
  PutRecord(&file_, kHeader, header);
}

uint16_t McapWriter::AddChannel(const std::string& topic, const std::string& schema_name,
                                const std::string& definition) {
  const uint16_t id = next_id_++;
  std::string schema, channel;
  Put<uint16_t>(&schema, id);
  PutString(&schema, schema_name);
  PutString(&schema, "ros2msg");
  PutString(&schema, definition);
  Put<uint16_t>(&channel, id);
  Put<uint16_t>(&channel, id);  // schema id = channel id: one schema per channel
  PutString(&channel, topic);
  PutString(&channel, "cdr");
  Put<uint32_t>(&channel, 0);  // metadata: an empty map
  std::string records;
  PutRecord(&records, kSchema, schema);
  PutRecord(&records, kChannel, channel);
  file_ += records;
  schemas_and_channels_ += records;
  return id;
}

void McapWriter::AddMessage(uint16_t channel_id, uint64_t log_time_ns, const std::string& cdr) {
  std::string message;
  Put<uint16_t>(&message, channel_id);
  Put<uint32_t>(&message, sequence_[channel_id]++);
  Put<uint64_t>(&message, log_time_ns);
  Put<uint64_t>(&message, log_time_ns);
  message += cdr;
  chunk_index_[channel_id].push_back({log_time_ns, chunk_.size()});
  PutRecord(&chunk_, kMessage, message);
  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  start_ns_ = std::min(start_ns_, log_time_ns);
  end_ns_ = std::max(end_ns_, log_time_ns);
  ++counts_[channel_id];
  ++messages_;
  if (chunk_.size() >= chunk_bytes_) FlushChunk();
}

void McapWriter::FlushChunk() {
  if (chunk_.empty()) return;
  std::string compressed;
  if (compression_ == "zstd") {
    compressed.resize(ZSTD_compressBound(chunk_.size()));
    constexpr int kZstdLevel = 1;  // rosbag2's "fast" preset
    const size_t n = ZSTD_compress(compressed.data(), compressed.size(), chunk_.data(), chunk_.size(), kZstdLevel);
    P4D_CHECK(!ZSTD_isError(n), "ZSTD_compress");
    compressed.resize(n);
  } else if (compression_ == "lz4") {
    compressed.resize(LZ4F_compressFrameBound(chunk_.size(), nullptr));
    const size_t n = LZ4F_compressFrame(compressed.data(), compressed.size(), chunk_.data(), chunk_.size(), nullptr);
    P4D_CHECK(!LZ4F_isError(n), "LZ4F_compressFrame");
    compressed.resize(n);
  } else {
    compressed = chunk_;
  }
  std::string chunk;
  Put<uint64_t>(&chunk, chunk_start_ns_);
  Put<uint64_t>(&chunk, chunk_end_ns_);
  Put<uint64_t>(&chunk, chunk_.size());
  Put<uint32_t>(&chunk, Crc32(reinterpret_cast<const uint8_t*>(chunk_.data()), chunk_.size()));
  PutString(&chunk, compression_);
  Put<uint64_t>(&chunk, compressed.size());
  chunk += compressed;
  const uint64_t chunk_offset = file_.size();
  PutRecord(&file_, kChunk, chunk);
  const uint64_t index_start = file_.size();
  std::string offsets;
  for (const auto& [channel, entries] : chunk_index_) {
    Put<uint16_t>(&offsets, channel);
    Put<uint64_t>(&offsets, file_.size());
    std::string index;
    Put<uint16_t>(&index, channel);
    Put<uint32_t>(&index, static_cast<uint32_t>(entries.size() * 2 * sizeof(uint64_t)));
    for (const auto& [time, offset] : entries) {
      Put<uint64_t>(&index, time);
      Put<uint64_t>(&index, offset);
    }
    PutRecord(&file_, kMessageIndex, index);
  }
  std::string chunk_index;
  Put<uint64_t>(&chunk_index, chunk_start_ns_);
  Put<uint64_t>(&chunk_index, chunk_end_ns_);
  Put<uint64_t>(&chunk_index, chunk_offset);
  Put<uint64_t>(&chunk_index, index_start - chunk_offset);
  Put<uint32_t>(&chunk_index, static_cast<uint32_t>(offsets.size()));
  chunk_index += offsets;
  Put<uint64_t>(&chunk_index, file_.size() - index_start);
  PutString(&chunk_index, compression_);
  Put<uint64_t>(&chunk_index, compressed.size());
  Put<uint64_t>(&chunk_index, chunk_.size());
  PutRecord(&chunk_indexes_, kChunkIndex, chunk_index);
  chunk_.clear();
  chunk_index_.clear();
  chunk_start_ns_ = UINT64_MAX;
  chunk_end_ns_ = 0;
  ++chunks_;
}

void McapWriter::Close() {
  FlushChunk();
  std::string data_end;
  Put<uint32_t>(&data_end, 0);  // the data section's CRC: not computed
  PutRecord(&file_, kDataEnd, data_end);
  uint64_t summary_start = 0;
  if (summary_) {
    summary_start = file_.size();
    file_ += schemas_and_channels_;
    std::string statistics;
    Put<uint64_t>(&statistics, messages_);
    Put<uint16_t>(&statistics, static_cast<uint16_t>(next_id_ - 1));
    Put<uint32_t>(&statistics, static_cast<uint32_t>(next_id_ - 1));
    Put<uint32_t>(&statistics, 0);  // attachments
    Put<uint32_t>(&statistics, 0);  // metadata
    Put<uint32_t>(&statistics, chunks_);
    Put<uint64_t>(&statistics, messages_ ? start_ns_ : 0);
    Put<uint64_t>(&statistics, end_ns_);
    Put<uint32_t>(&statistics, static_cast<uint32_t>(counts_.size() * (sizeof(uint16_t) + sizeof(uint64_t))));
    for (const auto& [channel, count] : counts_) {
      Put<uint16_t>(&statistics, channel);
      Put<uint64_t>(&statistics, count);
    }
    PutRecord(&file_, kStatistics, statistics);
    file_ += chunk_indexes_;
  }
  const size_t footer_at = file_.size();
  std::string footer;
  Put<uint64_t>(&footer, summary_start);
  Put<uint64_t>(&footer, 0);  // no summary offset section
  PutRecord(&file_, kFooter, footer + std::string(4, '\0'));
  const uint32_t crc =
      summary_ ? Crc32(reinterpret_cast<const uint8_t*>(file_.data()) + summary_start,
                       footer_at + kRecordPrefixBytes + 2 * sizeof(uint64_t) - summary_start)
               : 0;
  std::memcpy(file_.data() + footer_at + kRecordPrefixBytes + 2 * sizeof(uint64_t), &crc, sizeof(crc));
  file_.append(reinterpret_cast<const char*>(kMagic), kMagicBytes);
  WriteFileAtomically(path_, file_);
}

}  // namespace p4d::rosbag2

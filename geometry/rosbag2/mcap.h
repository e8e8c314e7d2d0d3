// MCAP files (https://mcap.dev/spec, major version 0): the reader of a rosbag2 recording's .mcap files and the small
// writer the tests and `p4d bench import` write them with.
//
// Reading: the magic at both ends; the summary section (schemas, channels, statistics, chunk indexes) through the
// footer when the file has one (its CRC checked when not 0), else a linear scan of the data section's records (a
// recording cut short: every complete record is read; a record cut short at the end of the file is counted,
// cut_short_bytes).
// Chunks uncompressed, zstd or lz4 (frame format), their uncompressed CRC checked when not 0. Messages are visited
// in the order of the file. The data section's CRC is not checked (it would need the whole file read again).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace p4d::rosbag2 {

// The most bytes a zstd frame of `compressed_bytes` can decompress to (a frame's own content size is the file's
// word: checked against this before anything is allocated): 32768-fold (an RLE block, 4 bytes for up to 128 KiB),
// and at most 1 GiB (one chunk or message).
inline uint64_t MaxZstdContentBytes(uint64_t compressed_bytes) {
  constexpr uint64_t kZstdMaxRatio = 32768;
  constexpr uint64_t kMaxBytes = uint64_t{1} << 30;
  return compressed_bytes > kMaxBytes / kZstdMaxRatio ? kMaxBytes : compressed_bytes * kZstdMaxRatio;
}

struct McapChannel {
  uint16_t id = 0;
  std::string topic;
  std::string message_encoding;  // "cdr" for rosbag2
  uint16_t schema_id = 0;        // 0: no schema
  std::string schema_name;       // "sensor_msgs/msg/Image"
  std::string schema_encoding;   // "ros2msg"
};

struct McapMessage {
  uint16_t channel_id = 0;
  uint64_t log_time_ns = 0;
  const uint8_t* data = nullptr;  // valid during the visit only
  size_t size = 0;
};

// Visits a message; returns false to stop.
using McapVisit = std::function<bool(const McapMessage&)>;

class McapReader {
 public:
  // InputError naming the file for a file that is not MCAP, a summary whose CRC differs, a channel naming a
  // schema the file lacks, a record cut short.
  explicit McapReader(const std::string& path);
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  const std::string& path() const { return path_; }
  const std::map<uint16_t, McapChannel>& channels() const { return channels_; }
  bool indexed() const { return indexed_; }  // the summary's chunk indexes were used (else a linear scan)
  // Messages per channel (the summary's statistics, else counted by the scan); empty when neither is known.
  const std::map<uint16_t, uint64_t>& message_counts() const { return counts_; }
  uint64_t start_ns() const { return start_ns_; }
  uint64_t end_ns() const { return end_ns_; }
  // Bytes at the end of a file without summary that hold a record cut short (the recording stopped inside it;
  // its messages are not read); 0 for a complete file.
  uint64_t cut_short_bytes() const { return cut_short_bytes_; }
  const std::set<std::string>& compressions() const { return compressions_; }  // of its chunks ("" = none)

  // Visits the messages of `channel_ids` in file order.
  void Read(const std::set<uint16_t>& channel_ids, const McapVisit& visit) const;
  // Visits the messages of `channel_id` logged at `log_time_ns` (random access through the chunks' time ranges).
  void ReadAt(uint16_t channel_id, uint64_t log_time_ns, const McapVisit& visit) const;

 private:
  // A chunk or a message record outside chunks.
  struct Block {
    uint64_t offset = 0;  // of the record's opcode
    uint64_t length = 0;  // of the record's content
    bool chunk = false;
    uint64_t start_ns = 0, end_ns = 0;
    std::set<uint16_t> channels;  // known from the chunk index's message indexes; empty: unknown
    int number = 0;               // chunks: 1, 2, ... in file order (for messages)
  };
  void ReadSummary(uint64_t summary_start, uint64_t summary_end);
  void ScanDataSection();
  void AddRecord(uint8_t opcode, const uint8_t* content, uint64_t length, uint64_t offset, bool in_summary);
  void CheckChannelSchemas();
  void NumberChunks();
  // Visits the records of a block (a chunk decompressed); false when `visit` stopped.
  bool VisitBlock(const Block& block, const std::set<uint16_t>& channel_ids, uint64_t at_ns, bool at,
                  const McapVisit& visit) const;
  std::string ChunkWhere(const Block& block) const;

  std::string path_;
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  bool indexed_ = false;
  std::map<uint16_t, std::pair<std::string, std::string>> schemas_;  // id -> (name, encoding)
  std::map<uint16_t, McapChannel> channels_;
  std::map<uint16_t, uint64_t> counts_;
  std::vector<Block> blocks_;
  uint64_t start_ns_ = 0, end_ns_ = 0;
  uint64_t cut_short_bytes_ = 0;
  std::set<std::string> compressions_;
  mutable std::string chunk_cache_;  // the last chunk decompressed (ReadAt of colour and depth in one chunk)
  mutable uint64_t chunk_cache_offset_ = 0;
  mutable bool chunk_cache_valid_ = false;
};

// Writes an MCAP file as rosbag2's storage plugin does (profile "ros2", ros2msg schemas, cdr channels): messages in
// chunks of about `chunk_bytes`, compressed ("", "zstd" or "lz4"), with message indexes, and a summary (schemas,
// channels, statistics, chunk indexes) unless `summary` is false. Written to `path` atomically on Close().
class McapWriter {
 public:
  McapWriter(std::string path, std::string compression, uint64_t chunk_bytes, bool summary = true);
  uint16_t AddChannel(const std::string& topic, const std::string& schema_name, const std::string& definition);
  void AddMessage(uint16_t channel_id, uint64_t log_time_ns, const std::string& cdr);
  void Close();

 private:
  void FlushChunk();
  std::string path_, compression_;
  uint64_t chunk_bytes_;
  bool summary_;
  std::string file_, chunk_;
  std::string schemas_and_channels_;  // their records, repeated in the summary
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // channel -> (time, offset in chunk)
  uint64_t chunk_start_ns_ = UINT64_MAX, chunk_end_ns_ = 0;
  std::string chunk_indexes_;
  std::map<uint16_t, uint64_t> counts_;
  uint64_t start_ns_ = UINT64_MAX, end_ns_ = 0, messages_ = 0;
  uint32_t chunks_ = 0;
  uint16_t next_id_ = 1;
  std::map<uint16_t, uint32_t> sequence_;
};

// CRC-32 (ISO-HDLC, zlib's) of `size` bytes, as MCAP uses.
uint32_t Crc32(const uint8_t* data, size_t size);

}  // namespace p4d::rosbag2

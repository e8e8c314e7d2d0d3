#include "geometry/rosbag2/rosbag2.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <sqlite3.h>
#include <zstd.h>

#include "core/error.h"
#include "core/yaml_fields.h"
#include "geometry/rosbag2/mcap.h"

namespace p4d::rosbag2 {
namespace fs = std::filesystem;
namespace {

constexpr const char* kMetadataFile = "metadata.yaml";
constexpr const char* kZstdSuffix = ".zstd";

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// A file's storage from its name ("x.mcap", "x.db3", "x.mcap.zstd"); "" for another name.
std::string StorageOfName(std::string name) {
  if (EndsWith(name, kZstdSuffix)) name.resize(name.size() - std::string(kZstdSuffix).size());
  if (EndsWith(name, ".mcap")) return "mcap";
  if (EndsWith(name, ".db3")) return "sqlite3";
  return "";
}

// What metadata.yaml says (the fields P4D uses).
struct Metadata {
  std::string storage;
  std::vector<std::string> files;  // relative to the folder
  std::string compression_format, compression_mode;
};

Metadata ReadMetadata(const std::string& path) {
  return ReadYaml(path, [&](const YAML::Node& root) {
    const Fields top(path, "");
    const YAML::Node info = top.Require(root, "rosbag2_bagfile_information");
    const Fields f(path, "rosbag2_bagfile_information");
    Metadata m;
    m.storage = f.Get<std::string>(info, "storage_identifier", "a storage name (mcap or sqlite3)");
    if (m.storage != "mcap" && m.storage != "sqlite3") {
      throw InputError(path, f.Name("storage_identifier"), "mcap or sqlite3", "'" + m.storage + "'");
    }
    const YAML::Node files = f.Require(info, "relative_file_paths");
    if (!files.IsSequence() || files.size() == 0) {
      throw InputError(path, f.Name("relative_file_paths"), "a list of the recording's files", Describe(files));
    }
    for (size_t i = 0; i < files.size(); ++i) {
      m.files.push_back(f.As<std::string>(files[i], "relative_file_paths[" + std::to_string(i) + "]", "a file name"));
    }
    if (info["compression_format"].IsDefined()) {
      m.compression_format = f.Get<std::string>(info, "compression_format", "a compression name (\"\" or zstd)");
      m.compression_mode = f.Get<std::string>(info, "compression_mode", "\"\", FILE or MESSAGE");
    }
    std::transform(m.compression_mode.begin(), m.compression_mode.end(), m.compression_mode.begin(), ::toupper);
    if (!m.compression_format.empty() && m.compression_format != "zstd") {
      throw InputError(path, f.Name("compression_format"), "\"\" or zstd", "'" + m.compression_format + "'");
    }
    if (!m.compression_format.empty() && m.compression_mode != "FILE" && m.compression_mode != "MESSAGE") {
      throw InputError(path, f.Name("compression_mode"), "FILE or MESSAGE", "'" + m.compression_mode + "'");
    }
    return m;
  });
}

// A file of FILE compression (FILE.zstd) decompressed into a temporary file, removed with this object.
class Decompressed {
 public:
  Decompressed(const std::string& path, const std::string& stem) {
    static int counter = 0;
    temporary_ = (fs::temp_directory_path() /
                  ("p4d_rosbag2_" + std::to_string(getpid()) + "_" + std::to_string(++counter) + "_" + stem))
                     .string();
    std::ifstream in(path, std::ios::binary);
    std::ofstream out(temporary_, std::ios::binary | std::ios::trunc);
    if (!in || !out) throw InputError(path, "file", "a readable zstd file and a writable temporary folder", "neither");
    ZSTD_DStream* stream = ZSTD_createDStream();
    std::vector<char> input(ZSTD_DStreamInSize()), output(ZSTD_DStreamOutSize());
    size_t last = 0;
    std::string error;
    while (error.empty()) {
      in.read(input.data(), static_cast<std::streamsize>(input.size()));
      if (in.gcount() <= 0) break;
      ZSTD_inBuffer source = {input.data(), static_cast<size_t>(in.gcount()), 0};
      while (source.pos < source.size) {
        ZSTD_outBuffer target = {output.data(), output.size(), 0};
        last = ZSTD_decompressStream(stream, &target, &source);
        if (ZSTD_isError(last)) {
          error = ZSTD_getErrorName(last);
          break;
        }
        out.write(output.data(), static_cast<std::streamsize>(target.pos));
      }
    }
    ZSTD_freeDStream(stream);
    if (error.empty() && last != 0) error = "the zstd frame ends early (truncated)";
    if (!error.empty()) {
      fs::remove(temporary_);
      throw InputError(path, "zstd file", "a complete zstd file (compression_mode FILE)", error);
    }
  }
  ~Decompressed() {
    std::error_code ignored;
    fs::remove(temporary_, ignored);
  }
  const std::string& path() const { return temporary_; }

 private:
  std::string temporary_;
};

// A .db3 file: tables topics(id, name, type, serialization_format, offered_qos_profiles[, type_description_hash])
// and messages(id, topic_id, timestamp, data); schema and metadata (newer distributions) are not needed.
class Db3File {
 public:
  struct Topic {
    int64_t id = 0;
    std::string name, type, serialization_format;
    int64_t count = 0;
  };

  explicit Db3File(const std::string& path, const std::string& shown) : shown_(shown) {
    // immutable: no journal or lock files (recordings sit in read-only folders)
    std::string uri = "file:";
    for (char c : path) {
      if (c == '%' || c == '?' || c == '#') {
        char escaped[4];
        std::snprintf(escaped, sizeof(escaped), "%%%02X", static_cast<unsigned char>(c));
        uri += escaped;
      } else {
        uri += c;
      }
    }
    uri += "?immutable=1";
    if (sqlite3_open_v2(uri.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr) != SQLITE_OK) {
      const std::string error = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw InputError(shown_, "sqlite3", "a rosbag2 .db3 file", error);
    }
    try {
      for (const char* table : {"topics", "messages"}) {
        int64_t found = 0;
        Query(std::string("SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = '") + table + "'",
              [&](sqlite3_stmt* s) { found = sqlite3_column_int64(s, 0); });
        if (found == 0) {
          throw InputError(shown_, std::string("table ") + table,
                           "a rosbag2 .db3 file (tables topics and messages)", "no " + std::string(table) + " table");
        }
      }
      std::map<int64_t, size_t> index;
      Query("SELECT id, name, type, serialization_format FROM topics ORDER BY id", [&](sqlite3_stmt* s) {
        Topic t;
        t.id = sqlite3_column_int64(s, 0);
        t.name = Text(s, 1);
        t.type = Text(s, 2);
        t.serialization_format = Text(s, 3);
        index[t.id] = topics.size();
        topics.push_back(t);
      });
      Query("SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages GROUP BY topic_id",
            [&](sqlite3_stmt* s) {
              const auto it = index.find(sqlite3_column_int64(s, 0));
              if (it != index.end()) topics[it->second].count = sqlite3_column_int64(s, 1);
              const int64_t first = sqlite3_column_int64(s, 2), last = sqlite3_column_int64(s, 3);
              start_ns = start_ns == 0 ? first : std::min(start_ns, first);
              end_ns = std::max(end_ns, last);
            });
    } catch (...) {
      sqlite3_close(db_);
      throw;
    }
  }
  ~Db3File() { sqlite3_close(db_); }
  Db3File(const Db3File&) = delete;
  Db3File& operator=(const Db3File&) = delete;

  // Visits (topic id, timestamp, data, size) of the messages of `ids` in the order recorded; false stops.
  template <typename Visit>
  void Read(const std::set<int64_t>& ids, int64_t at_ns, bool at, Visit&& visit) const {
    if (ids.empty()) return;
    std::string list;
    for (int64_t id : ids) list += (list.empty() ? "" : ", ") + std::to_string(id);
    const std::string sql = "SELECT topic_id, timestamp, data FROM messages WHERE topic_id IN (" + list + ")" +
                            (at ? " AND timestamp = " + std::to_string(at_ns) : "") + " ORDER BY id";
    bool go_on = true;
    Query(sql, [&](sqlite3_stmt* s) {
      if (!go_on) return;
      const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(s, 2));
      const size_t size = static_cast<size_t>(sqlite3_column_bytes(s, 2));
      go_on = visit(sqlite3_column_int64(s, 0), sqlite3_column_int64(s, 1), data, size);
    });
  }

  std::vector<Topic> topics;
  int64_t start_ns = 0, end_ns = 0;

 private:
  static std::string Text(sqlite3_stmt* s, int column) {
    const unsigned char* text = sqlite3_column_text(s, column);
    return text ? reinterpret_cast<const char*>(text) : "";
  }
  template <typename Row>
  void Query(const std::string& sql, Row&& row) const {
    sqlite3_stmt* statement = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &statement, nullptr) != SQLITE_OK) {
      throw InputError(shown_, "sqlite3", "a rosbag2 .db3 file (" + sql + ")", sqlite3_errmsg(db_));
    }
    int rc;
    while ((rc = sqlite3_step(statement)) == SQLITE_ROW) row(statement);
    const std::string error = sqlite3_errmsg(db_);
    sqlite3_finalize(statement);
    if (rc != SQLITE_DONE) throw InputError(shown_, "sqlite3", "a readable rosbag2 .db3 file", error);
  }

  sqlite3* db_ = nullptr;
  std::string shown_;
};

// One file of the recording and its topics' indices into the recording's topic list.
struct File {
  std::string path;  // as the user knows it (the .zstd for FILE compression)
  std::unique_ptr<Decompressed> decompressed;
  std::unique_ptr<McapReader> mcap;
  std::unique_ptr<Db3File> db3;
  std::map<int64_t, size_t> topic_of;  // channel or topic id -> index into topics_
};

class RecordingImpl : public Recording {
 public:
  RecordingImpl(const std::string& path, const OpenOptions& options) : path_(path) {
    std::vector<std::string> paths;
    Metadata meta;
    const fs::path metadata_path =
        fs::is_directory(path) ? fs::path(path) / kMetadataFile : fs::path(path).parent_path() / kMetadataFile;
    if (fs::is_directory(path)) {
      if (!fs::is_regular_file(metadata_path)) {
        throw InputError(path, kMetadataFile, "a rosbag2 folder (metadata.yaml and its .mcap or .db3 files)",
                         "no metadata.yaml");
      }
      meta = ReadMetadata(metadata_path.string());
      storage_ = meta.storage;
      for (const std::string& name : meta.files) {
        const std::string file = (fs::path(path) / name).string();
        if (fs::is_regular_file(file)) {
          paths.push_back(file);
        } else if (options.skip_missing_files) {
          missing_.push_back(file);
        } else {
          throw InputError(metadata_path.string(), "relative_file_paths",
                           "every split it lists in " + path + " (or --skip-missing-splits)",
                           "no file '" + name + "' (" + std::to_string(meta.files.size()) + " splits listed)");
        }
      }
      if (paths.empty()) {
        throw InputError(metadata_path.string(), "relative_file_paths", "at least one split present",
                         "none of its " + std::to_string(meta.files.size()) + " files");
      }
    } else {
      if (!fs::is_regular_file(path)) throw InputError(path, "file", "a ROS 2 recording", "no such file or folder");
      storage_ = StorageOfName(path);
      if (storage_.empty()) throw InputError(path, "file", "a .mcap or .db3 file (or a rosbag2 folder)", "another");
      paths.push_back(path);
      if (fs::is_regular_file(metadata_path)) {  // the file's folder may say how its messages are compressed
        const Metadata folder = ReadMetadata(metadata_path.string());
        const std::string name = fs::path(path).filename().string();
        if (std::find(folder.files.begin(), folder.files.end(), name) != folder.files.end()) meta = folder;
      }
    }
    message_compression_ = meta.compression_mode == "MESSAGE";
    if (!meta.compression_format.empty()) compression_ = meta.compression_format + " " + meta.compression_mode;
    for (const std::string& p : paths) OpenFile(p);
  }

  const std::string& path() const override { return path_; }
  const std::string& storage() const override { return storage_; }
  const std::vector<TopicInfo>& topics() const override { return topics_; }
  const std::vector<std::string>& files() const override { return file_paths_; }
  const std::vector<std::string>& missing_files() const override { return missing_; }
  std::string compression() const override {
    std::string chunks;
    for (const std::string& c : chunk_compressions_) chunks += (chunks.empty() ? "" : ", ") + c;
    if (chunks.empty()) return compression_;
    return (compression_.empty() ? "" : compression_ + "; ") + "mcap chunks: " + chunks;
  }
  int64_t start_ns() const override { return start_ns_; }
  int64_t end_ns() const override { return end_ns_; }
  int64_t cut_short_bytes() const override { return cut_short_bytes_; }

  void Read(const std::vector<std::string>& topics, const MessageVisit& visit) const override {
    const std::set<std::string> wanted(topics.begin(), topics.end());
    bool go_on = true;
    for (const File& file : files_) {
      std::set<int64_t> ids;
      for (const auto& [id, topic] : file.topic_of) {
        if (wanted.count(topics_[topic].name)) ids.insert(id);
      }
      ReadFile(file, ids, 0, false, visit, &go_on);
      if (!go_on) return;
    }
  }

  void ReadAt(const std::string& topic, int64_t log_time_ns, const MessageVisit& visit) const override {
    bool go_on = true;
    for (const File& file : files_) {
      std::set<int64_t> ids;
      for (const auto& [id, t] : file.topic_of) {
        if (topics_[t].name == topic) ids.insert(id);
      }
      ReadFile(file, ids, log_time_ns, true, visit, &go_on);
      if (!go_on) return;
    }
  }

 private:
  size_t TopicIndex(const std::string& name, const std::string& type, const std::string& format,
                    const std::string& file) {
    for (size_t i = 0; i < topics_.size(); ++i) {
      if (topics_[i].name == name) return i;
    }
    topics_.push_back({name, type, format, 0, file});
    return topics_.size() - 1;
  }

  void OpenFile(const std::string& path) {
    File file;
    file.path = path;
    std::string readable = path;
    if (EndsWith(path, kZstdSuffix)) {
      file.decompressed = std::make_unique<Decompressed>(path, fs::path(path).stem().string());
      readable = file.decompressed->path();
      if (compression_.empty()) compression_ = "zstd FILE";
    }
    int64_t first = 0, last = 0;
    if (StorageOfName(path) == "mcap") {
      file.mcap = std::make_unique<McapReader>(readable);
      for (const auto& [id, channel] : file.mcap->channels()) {
        const auto count = file.mcap->message_counts().find(id);
        const size_t t = TopicIndex(channel.topic, channel.schema_name, channel.message_encoding, path);
        topics_[t].message_count += count == file.mcap->message_counts().end() ? 0 : count->second;
        file.topic_of[id] = t;
      }
      first = static_cast<int64_t>(file.mcap->start_ns());
      last = static_cast<int64_t>(file.mcap->end_ns());
      cut_short_bytes_ += static_cast<int64_t>(file.mcap->cut_short_bytes());
      for (const std::string& c : file.mcap->compressions()) chunk_compressions_.insert(c.empty() ? "none" : c);
    } else if (StorageOfName(path) == "sqlite3") {
      file.db3 = std::make_unique<Db3File>(readable, path);
      for (const Db3File::Topic& topic : file.db3->topics) {
        const size_t t = TopicIndex(topic.name, topic.type, topic.serialization_format, path);
        topics_[t].message_count += topic.count;
        file.topic_of[topic.id] = t;
      }
      first = file.db3->start_ns;
      last = file.db3->end_ns;
    } else {
      throw InputError(path, "file", "a .mcap or .db3 file (storage " + storage_ + ")", "another name");
    }
    if (first != 0 || last != 0) {
      start_ns_ = start_ns_ == 0 ? first : std::min(start_ns_, first);
      end_ns_ = std::max(end_ns_, last);
    }
    file_paths_.push_back(path);
    files_.push_back(std::move(file));
  }

  // Visits the messages of `ids` in `file` (those at `at_ns` when `at`), their bytes decompressed (MESSAGE mode).
  void ReadFile(const File& file, const std::set<int64_t>& ids, int64_t at_ns, bool at, const MessageVisit& visit,
                bool* go_on) const {
    if (ids.empty()) return;
    const auto use = [&](int64_t id, int64_t time, const uint8_t* data, size_t size) {
      RawMessage m;
      m.topic = &topics_[file.topic_of.at(id)];
      m.log_time_ns = time;
      m.file = &file.path;
      m.data = data;
      m.size = size;
      if (message_compression_) Decompress(&m);
      *go_on = visit(m);
      return *go_on;
    };
    if (file.mcap) {
      std::set<uint16_t> channels;
      for (int64_t id : ids) channels.insert(static_cast<uint16_t>(id));
      const McapVisit mcap_visit = [&](const McapMessage& m) {
        return use(m.channel_id, static_cast<int64_t>(m.log_time_ns), m.data, m.size);
      };
      if (at) {
        for (uint16_t channel : channels) {
          file.mcap->ReadAt(channel, static_cast<uint64_t>(at_ns), mcap_visit);
          if (!*go_on) return;
        }
      } else {
        file.mcap->Read(channels, mcap_visit);
      }
    } else {
      file.db3->Read(ids, at_ns, at, use);
    }
  }

  // A message of compression_mode MESSAGE: its bytes one zstd frame.
  void Decompress(RawMessage* m) const {
    const unsigned long long size = ZSTD_getFrameContentSize(m->data, m->size);
    const std::string where = *m->file + ": " + m->topic->name;
    if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN) {
      throw InputError(where, "message", "a zstd frame with its size (compression_mode MESSAGE)",
                       std::to_string(m->size) + " bytes of something else");
    }
    if (size > MaxZstdContentBytes(m->size)) {
      throw InputError(where, "message", "a zstd frame of at most " + std::to_string(MaxZstdContentBytes(m->size)) +
                       " bytes (what its " + std::to_string(m->size) + " bytes can hold)",
                       "one declaring " + std::to_string(size));
    }
    message_buffer_.resize(size);
    const size_t n = ZSTD_decompress(message_buffer_.data(), size, m->data, m->size);
    if (ZSTD_isError(n) || n != size) {
      throw InputError(where, "message", "a complete zstd frame of " + std::to_string(size) + " bytes",
                       ZSTD_isError(n) ? ZSTD_getErrorName(n) : std::to_string(n) + " bytes");
    }
    m->data = reinterpret_cast<const uint8_t*>(message_buffer_.data());
    m->size = size;
  }

  std::string path_, storage_, compression_;
  std::set<std::string> chunk_compressions_;
  bool message_compression_ = false;
  std::vector<File> files_;
  std::vector<std::string> file_paths_, missing_;
  std::vector<TopicInfo> topics_;
  int64_t start_ns_ = 0, end_ns_ = 0, cut_short_bytes_ = 0;
  mutable std::string message_buffer_;
};

}  // namespace

std::unique_ptr<Recording> Recording::Open(const std::string& path, const OpenOptions& options) {
  return std::make_unique<RecordingImpl>(path, options);
}

bool IsRecordingPath(const std::string& path) {
  std::error_code error;
  if (fs::is_directory(path, error)) return fs::is_regular_file(fs::path(path) / kMetadataFile, error);
  return !StorageOfName(fs::path(path).filename().string()).empty();
}

std::string RosTypeName(const std::string& type) {
  const size_t at = type.find("/msg/");
  if (at == std::string::npos) return type;
  return type.substr(0, at) + "/" + type.substr(at + 5);
}

}  // namespace p4d::rosbag2

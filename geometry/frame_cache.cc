#include "geometry/frame_cache.h"

#include <fcntl.h>
#include <lz4.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <functional>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/error.h"

namespace p4d {
namespace {

// LZ4 is kept for a camera and kind of image when its first image shrinks to at most this share (real colour
// images barely compress: stored raw, no time spent compressing them again).
constexpr double kWorthCompressing = 0.8;
// The most of the temporary folder's free space (at the start) the cache takes: other workers and the outputs need
// the rest.
constexpr double kShareOfFreeSpace = 0.25;
// An image that would pass the budget even at a quarter of its pixels' bytes is refused before compressing it
// (a guess: LZ4 shrinks depth and colour less than that; the masks it shrinks more are small).
constexpr int64_t kBestCompression = 4;

// An unlinked temporary file in $TMPDIR (else /tmp), -1 when none can be made.
int OpenTemporaryFile() {
  const char* dir = std::getenv("TMPDIR");
  const std::string folder = dir && *dir ? dir : "/tmp";
  int fd = ::open(folder.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd >= 0) return fd;
  std::string name = folder + "/p4d_frames.XXXXXX";  // file systems without O_TMPFILE
  fd = ::mkostemp(name.data(), O_CLOEXEC);
  if (fd >= 0) ::unlink(name.c_str());
  return fd;
}

bool WriteAll(int fd, const char* data, int64_t size, int64_t offset) {
  while (size > 0) {
    const ssize_t n = ::pwrite(fd, data, static_cast<size_t>(size), offset);
    if (n <= 0) return false;
    data += n, size -= n, offset += n;
  }
  return true;
}

bool ReadAll(int fd, char* data, int64_t size, int64_t offset) {
  while (size > 0) {
    const ssize_t n = ::pread(fd, data, static_cast<size_t>(size), offset);
    if (n <= 0) return false;
    data += n, size -= n, offset += n;
  }
  return true;
}

}  // namespace

FrameCache::FrameCache(int64_t budget_bytes) : budget_bytes_(budget_bytes), fd_(OpenTemporaryFile()) {
  P4D_CHECK(budget_bytes > 0, "a frame cache needs a budget > 0");
  struct statvfs fs {};
  if (fd_ >= 0 && ::fstatvfs(fd_, &fs) == 0) {
    const int64_t free_bytes = static_cast<int64_t>(fs.f_bavail) * static_cast<int64_t>(fs.f_frsize);
    budget_bytes_ = std::min(budget_bytes_, static_cast<int64_t>(free_bytes * kShareOfFreeSpace));
  }
}

FrameCache::~FrameCache() {
  if (fd_ >= 0) ::close(fd_);
}

FrameCache::Key FrameCache::FileKey(Kind kind, const std::string& path) {
  Key key;
  key.kind = kind;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return key;
  key.valid = true;
  key.device = st.st_dev;
  key.inode = st.st_ino;
  key.size = st.st_size;
  key.mtime_ns = static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  return key;
}

FrameCache::Key FrameCache::SourceKey(Kind kind, int camera, int frame) {
  Key key;
  key.kind = kind;
  key.valid = true;
  key.camera = camera;
  key.frame = frame;
  return key;
}

size_t FrameCache::KeyHash::operator()(const Key& k) const {
  // boost::hash_combine's mixing over the fields.
  size_t h = std::hash<int>()(static_cast<int>(k.kind) * 2 + k.valid);
  for (const uint64_t v : {k.device, k.inode, static_cast<uint64_t>(k.size), static_cast<uint64_t>(k.mtime_ns),
                           static_cast<uint64_t>(k.camera), static_cast<uint64_t>(k.frame)}) {
    h ^= std::hash<uint64_t>()(v) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  }
  return h;
}

template <typename Image, typename Pixels>
bool FrameCache::GetImage(const Key& key, Image* image, Pixels* pixels, bool wait) {
  Entry e;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      const auto it = entries_.find(key);
      if (it != entries_.end()) {
        e = it->second;
        counts_.hits += it->second.unclaimed ? 0 : 1;
        it->second.unclaimed = false;
        break;
      }
      if (!wait) return false;
      if (decoding_.insert(key).second) return false;  // nobody is decoding it: the caller does
      decoded_.wait(lock);
    }
  }
  pixels->resize(static_cast<size_t>(e.raw_size) / sizeof((*pixels)[0]));
  char* out = reinterpret_cast<char*>(pixels->data());
  bool ok = false;
  if (!e.compressed) {
    ok = ReadAll(fd_, out, e.size, e.offset);
  } else {
    thread_local std::vector<char> packed;  // scratch: one image in LZ4
    packed.resize(static_cast<size_t>(e.size));
    ok = ReadAll(fd_, packed.data(), e.size, e.offset) &&
         LZ4_decompress_safe(packed.data(), out, static_cast<int>(e.size), static_cast<int>(e.raw_size)) ==
             e.raw_size;
  }
  // The file is this process's own: a short read or a bad block is a bug, not input.
  P4D_CHECK(ok, "the frame cache's temporary file could not be read back");
  image->width = e.width;
  image->height = e.height;
  return true;
}

bool FrameCache::Get(const Key& key, DepthImage* image) { return GetImage(key, image, &image->data, false); }
bool FrameCache::Get(const Key& key, ColorImage* image) { return GetImage(key, image, &image->rgb, false); }
bool FrameCache::Get(const Key& key, GreyImage* image) { return GetImage(key, image, &image->data, false); }
bool FrameCache::Get(const Key& key, LabelImage* image) { return GetImage(key, image, &image->data, false); }

bool FrameCache::StartPrefetch(const Key& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.count(key)) return false;
  return decoding_.insert(key).second;
}

void FrameCache::FinishDecoding(const Key& key) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    decoding_.erase(key);
  }
  decoded_.notify_all();
}

bool FrameCache::Store(const Key& key, int camera, int width, int height, const void* pixels, int64_t raw_size,
                       bool prefetched) {
  if (!key.valid || raw_size == 0) return false;
  const std::pair<Kind, int> group(key.kind, camera);
  bool compress = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (entries_.count(key)) return true;
    // No file, or an image that cannot fit even at LZ4's best: no time spent compressing it.
    if (fd_ < 0 || !writable_ || end_ + raw_size / kBestCompression > budget_bytes_) {
      ++counts_.not_stored;
      return false;
    }
    const auto choice = compress_.find(group);
    compress = choice == compress_.end() || choice->second;
  }
  // Compressed outside the lock: a read-ahead and the pass it reads for store and read at the same time.
  thread_local std::vector<char> packed;  // scratch: one image in LZ4
  const char* raw = static_cast<const char*>(pixels);
  int64_t packed_size = 0;
  if (compress) {
    packed.resize(static_cast<size_t>(LZ4_compressBound(static_cast<int>(raw_size))));
    packed_size = LZ4_compress_default(raw, packed.data(), static_cast<int>(raw_size), static_cast<int>(packed.size()));
  }
  bool compressed = false;
  int64_t size = raw_size, offset = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (entries_.count(key)) return true;
    auto choice = compress_.find(group);
    if (choice == compress_.end()) {
      choice = compress_.emplace(group, packed_size > 0 && packed_size <= kWorthCompressing * raw_size).first;
    }
    compressed = compress && choice->second;
    if (compressed) size = packed_size;
    if (end_ + size > budget_bytes_) {
      ++counts_.not_stored;
      return false;
    }
    offset = end_;  // reserved: the bytes are written outside the lock
    end_ += size;
  }
  const bool written = WriteAll(fd_, compressed ? packed.data() : raw, size, offset);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!written) {  // a full disk: nothing more is stored
    writable_ = false;
    ++counts_.not_stored;
    return false;
  }
  entries_[key] = Entry{offset, size, raw_size, width, height, compressed, prefetched};
  ++counts_.stored;
  counts_.stored_bytes += size;
  counts_.raw_bytes += raw_size;
  return true;
}

bool FrameCache::Put(const Key& key, int camera, const DepthImage& image) {
  return Store(key, camera, image.width, image.height, PixelData(image), PixelBytes(image), false);
}
bool FrameCache::Put(const Key& key, int camera, const ColorImage& image) {
  return Store(key, camera, image.width, image.height, PixelData(image), PixelBytes(image), false);
}
bool FrameCache::Put(const Key& key, int camera, const GreyImage& image) {
  return Store(key, camera, image.width, image.height, PixelData(image), PixelBytes(image), false);
}
bool FrameCache::Put(const Key& key, int camera, const LabelImage& image) {
  return Store(key, camera, image.width, image.height, PixelData(image), PixelBytes(image), false);
}

FrameCache::Counts FrameCache::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

}  // namespace p4d

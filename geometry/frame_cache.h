// Decoded frames kept for the later passes over one episode. `p4d annotate` reads every frame in several stages
// (segmentation's background and per-frame passes, tracking, the overlay videos, the viewer's cloud), and decoding
// the PNG / JPEG files again in each was half of its time. An Episode with a FrameCache (episode.h) decodes each
// image once: the loaders of episode.h look it up first and store what they decode; segmentation stores each mask
// as it writes it (geometry/segment/mask_output.cc), so no later pass decodes it.
//
// Each image's pixels go, compressed with LZ4 (kept raw for a camera and kind of image where LZ4 saves less than a
// fifth: real colour), to an unlinked temporary file in $TMPDIR (else /tmp): the process's memory does not grow
// with the episode (the file's pages are the kernel's page cache; on a tmpfs $TMPDIR they are memory), only an index
// of ~50 bytes per image. Lossless: a hit returns the pixels that were decoded. Up to a byte budget; past it, or when
// the file cannot be written (a full disk), images are decoded as without a cache (counted, never an error).
// Thread-safe.
//
// Images are keyed by their file (device, inode, size and modification time: a file rewritten in the run is another
// key) or, for episodes read through a FrameSource (HDF5, bags), by camera and frame.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geometry/image.h"

namespace p4d {

class FrameCache {
 public:
  struct Counts {
    int64_t hits = 0;          // images returned from the cache
    int64_t stored = 0;        // images stored (each was decoded once)
    int64_t not_stored = 0;    // images decoded but not stored: the budget was reached or the file not writable
    int64_t stored_bytes = 0;  // bytes in the temporary file
    int64_t raw_bytes = 0;     // the stored images' pixels, uncompressed
  };

  // `budget_bytes` > 0: the most bytes the temporary file may hold (at most a quarter of its file system's free
  // space at the start).
  explicit FrameCache(int64_t budget_bytes);
  ~FrameCache();
  FrameCache(const FrameCache&) = delete;
  FrameCache& operator=(const FrameCache&) = delete;

  // The kind of image, part of the key (one file is decoded differently as colour and as grey).
  enum class Kind : char { kDepth = 'd', kColor = 'c', kGrey = 'g', kLabel = 'l' };
  // An image's key: a file by its identity (device, inode, size, modification time: no path kept), or a
  // FrameSource's camera and frame.
  struct Key {
    Kind kind = Kind::kDepth;
    bool valid = false;  // false: a file that could not be stat'ed (never cached)
    uint64_t device = 0, inode = 0;
    int64_t size = 0, mtime_ns = 0;
    int camera = -1, frame = -1;  // a FrameSource's image; -1 for a file
    bool operator==(const Key& o) const {
      return kind == o.kind && valid == o.valid && device == o.device && inode == o.inode && size == o.size &&
             mtime_ns == o.mtime_ns && camera == o.camera && frame == o.frame;
    }
  };
  // The key of the image of `path` decoded as `kind`; not valid when the file cannot be stat'ed.
  static Key FileKey(Kind kind, const std::string& path);
  // The key of camera `camera`'s frame `frame` of a FrameSource, decoded as `kind`.
  static Key SourceKey(Kind kind, int camera, int frame);

  // Get: the image stored under `key` into *image; false when there is none. Put: stores a decoded image; `camera`
  // groups images for the choice of compression (with the key's kind).
  bool Get(const Key& key, DepthImage* image);
  bool Get(const Key& key, ColorImage* image);
  bool Get(const Key& key, GreyImage* image);
  bool Get(const Key& key, LabelImage* image);
  void Put(const Key& key, int camera, const DepthImage& image);
  void Put(const Key& key, int camera, const ColorImage& image);
  void Put(const Key& key, int camera, const GreyImage& image);
  void Put(const Key& key, int camera, const LabelImage& image);
  // The image stored under `key`, else `decode()`'s, stored (a key that is not valid is never stored).
  template <typename Image, typename Decode>
  Image GetOrDecode(const Key& key, int camera, Decode decode) {
    Image image;
    if (key.valid && Get(key, &image)) return image;
    image = decode();
    Put(key, camera, image);
    return image;
  }

  Counts counts() const;

 private:
  struct Entry {
    int64_t offset = 0;    // in the file
    int64_t size = 0;      // bytes there
    int64_t raw_size = 0;  // bytes of the pixels
    int width = 0, height = 0;
    bool compressed = false;  // LZ4, else raw
  };
  struct KeyHash {
    size_t operator()(const Key& k) const;
  };
  template <typename Image, typename Pixels>
  bool GetImage(const Key& key, Image* image, Pixels* pixels);
  void Store(const Key& key, int camera, int width, int height, const void* pixels, int64_t raw_size);

  mutable std::mutex mutex_;
  int64_t budget_bytes_;
  int fd_ = -1;           // the unlinked temporary file; -1 when none could be made (nothing is stored)
  bool writable_ = true;  // false after a write failed (a full disk): nothing more is stored
  std::unordered_map<Key, Entry, KeyHash> entries_;
  std::map<std::pair<Kind, int>, bool> compress_;  // per kind and camera: LZ4 was worth it on the first image
  std::vector<char> packed_;                       // scratch: one image in LZ4
  Counts counts_;
};

}  // namespace p4d

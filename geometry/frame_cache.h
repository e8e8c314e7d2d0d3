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
// Thread-safe: a read-ahead (geometry/read_ahead.h) decodes into it on a thread of its own while a pass reads it;
// each image is still decoded once (a thread asking for an image another one is decoding waits for it), and LZ4 and
// the file's reads and writes run outside its lock.
//
// Images are keyed by their file (device, inode, size and modification time: a file rewritten in the run is another
// key) or, for episodes read through a FrameSource (HDF5, bags), by camera and frame.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <unordered_set>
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
  // groups images for the choice of compression (with the key's kind); false when it was not stored (the budget,
  // the disk, or a key that is not valid).
  bool Get(const Key& key, DepthImage* image);
  bool Get(const Key& key, ColorImage* image);
  bool Get(const Key& key, GreyImage* image);
  bool Get(const Key& key, LabelImage* image);
  bool Put(const Key& key, int camera, const DepthImage& image);
  bool Put(const Key& key, int camera, const ColorImage& image);
  bool Put(const Key& key, int camera, const GreyImage& image);
  bool Put(const Key& key, int camera, const LabelImage& image);
  // The image stored under `key`, else `decode()`'s, stored (a key that is not valid is never stored). While
  // another thread decodes the same key (a read-ahead, geometry/read_ahead.h), waits for its image instead of
  // decoding it again.
  template <typename Image, typename Decode>
  Image GetOrDecode(const Key& key, int camera, Decode decode) {
    Image image;
    if (!key.valid) return decode();
    if (Claim(key, &image)) return image;
    const Decoding decoding(this, key);  // other threads asking for the key wait until this one is done
    image = decode();
    Put(key, camera, image);
    return image;
  }
  // A read-ahead's decode: `decode()`'s image stored under `key` unless it is stored or being decoded already. Its
  // first Get or GetOrDecode is not counted as a hit (a pass that decoded it itself would not have found it), so
  // the counts do not depend on which thread decoded an image. A key that is not valid (no such file yet) is
  // skipped. False when the caller should stop reading ahead: the image was not stored (the budget, the disk), or
  // `decode()` threw (the pass that asks for the image then decodes it again and reports the error itself).
  template <typename Image, typename Decode>
  bool Prefetch(const Key& key, int camera, Decode decode) {
    if (!key.valid) return true;
    if (!StartPrefetch(key)) return true;
    const Decoding decoding(this, key);
    Image image;
    try {
      image = decode();
    } catch (...) {  // any failure: the pass reports it when it decodes the image itself
      return false;
    }
    return Store(key, camera, image.width, image.height, PixelData(image), PixelBytes(image), /*prefetched=*/true);
  }

  Counts counts() const;

 private:
  struct Entry {
    int64_t offset = 0;    // in the file
    int64_t size = 0;      // bytes there
    int64_t raw_size = 0;  // bytes of the pixels
    int width = 0, height = 0;
    bool compressed = false;  // LZ4, else raw
    bool unclaimed = false;   // stored by a read-ahead and not asked for yet: its first Get is no hit
  };
  struct KeyHash {
    size_t operator()(const Key& k) const;
  };
  // Marks a key as being decoded by this thread for its lifetime; other threads' Claim of it waits.
  class Decoding {
   public:
    Decoding(FrameCache* cache, const Key& key) : cache_(cache), key_(key) {}
    ~Decoding() { cache_->FinishDecoding(key_); }
    Decoding(const Decoding&) = delete;
    Decoding& operator=(const Decoding&) = delete;

   private:
    FrameCache* cache_;
    Key key_;
  };
  template <typename Image, typename Pixels>
  bool GetImage(const Key& key, Image* image, Pixels* pixels, bool wait);
  // The image under `key` into *image (waiting while another thread decodes it); else false, and the key is marked
  // as being decoded by the caller, who must then hold a Decoding for it.
  bool Claim(const Key& key, DepthImage* image) { return GetImage(key, image, &image->data, true); }
  bool Claim(const Key& key, ColorImage* image) { return GetImage(key, image, &image->rgb, true); }
  bool Claim(const Key& key, GreyImage* image) { return GetImage(key, image, &image->data, true); }
  bool Claim(const Key& key, LabelImage* image) { return GetImage(key, image, &image->data, true); }
  // False when `key` is stored or being decoded; else marks it as being decoded by the caller.
  bool StartPrefetch(const Key& key);
  void FinishDecoding(const Key& key);
  static const void* PixelData(const DepthImage& image) { return image.data.data(); }
  static const void* PixelData(const ColorImage& image) { return image.rgb.data(); }
  static const void* PixelData(const GreyImage& image) { return image.data.data(); }
  static const void* PixelData(const LabelImage& image) { return image.data.data(); }
  static int64_t PixelBytes(const DepthImage& image) { return image.data.size() * sizeof(uint16_t); }
  static int64_t PixelBytes(const ColorImage& image) { return image.rgb.size(); }
  static int64_t PixelBytes(const GreyImage& image) { return image.data.size(); }
  static int64_t PixelBytes(const LabelImage& image) { return image.data.size() * sizeof(uint16_t); }
  bool Store(const Key& key, int camera, int width, int height, const void* pixels, int64_t raw_size,
             bool prefetched);

  mutable std::mutex mutex_;
  int64_t budget_bytes_;
  int fd_ = -1;           // the unlinked temporary file; -1 when none could be made (nothing is stored)
  bool writable_ = true;  // false after a write failed (a full disk): nothing more is stored
  std::condition_variable decoded_;  // signalled when a key being decoded is done
  std::unordered_map<Key, Entry, KeyHash> entries_;
  std::unordered_set<Key, KeyHash> decoding_;      // keys a thread is decoding now
  std::map<std::pair<Kind, int>, bool> compress_;  // per kind and camera: LZ4 was worth it on the first image
  int64_t end_ = 0;                                // bytes of the file reserved for images (stored or being written)
  Counts counts_;
};

}  // namespace p4d

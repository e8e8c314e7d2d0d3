#include "geometry/frame_cache.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <future>
#include <random>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "core/test_util.h"
#include "geometry/episode.h"
#include "geometry/read_ahead.h"
#include "geometry/test_episode.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

constexpr int64_t kBudget = 64 << 20;

ColorImage NoiseColor(int width, int height, uint32_t seed) {
  ColorImage image;
  image.width = width;
  image.height = height;
  std::mt19937 random(seed);
  image.rgb.resize(static_cast<size_t>(3) * width * height);
  for (uint8_t& v : image.rgb) v = static_cast<uint8_t>(random());
  return image;
}

TEST(FrameCache, ReturnsWhatWasStoredRawAndCompressed) {
  FrameCache cache(kBudget);
  // Noise does not compress: camera 0's colour is stored raw. A smooth depth ramp does: camera 0's depth in LZ4.
  const ColorImage noise = NoiseColor(64, 48, 1);
  DepthImage ramp;
  ramp.width = 64;
  ramp.height = 48;
  for (int i = 0; i < 64 * 48; ++i) ramp.data.push_back(static_cast<uint16_t>(1000 + i / 64));
  const FrameCache::Key color_key = FrameCache::SourceKey(FrameCache::Kind::kColor, 0, 0);
  const FrameCache::Key depth_key = FrameCache::SourceKey(FrameCache::Kind::kDepth, 0, 0);
  ColorImage color;
  EXPECT_FALSE(cache.Get(color_key, &color));
  cache.Put(color_key, 0, noise);
  cache.Put(depth_key, 0, ramp);
  ASSERT_TRUE(cache.Get(color_key, &color));
  EXPECT_EQ(color.width, 64);
  EXPECT_EQ(color.height, 48);
  EXPECT_EQ(color.rgb, noise.rgb);
  DepthImage depth;
  ASSERT_TRUE(cache.Get(depth_key, &depth));
  EXPECT_EQ(depth.data, ramp.data);
  const FrameCache::Counts counts = cache.counts();
  EXPECT_EQ(counts.stored, 2);
  EXPECT_EQ(counts.hits, 2);
  EXPECT_EQ(counts.raw_bytes, 64 * 48 * 3 + 64 * 48 * 2);
  // Raw noise (9216 bytes) plus a ramp LZ4 shrinks well below its 6144 bytes.
  EXPECT_GT(counts.stored_bytes, 9216);
  EXPECT_LT(counts.stored_bytes, 9216 + 6144 / 4);
  // A kind is part of the key: the colour key holds no depth.
  EXPECT_FALSE(cache.Get(FrameCache::SourceKey(FrameCache::Kind::kDepth, 0, 1), &depth));
}

TEST(FrameCache, StopsStoringAtItsBudget) {
  FrameCache cache(20000);  // two raw 9216-byte images fit, a third does not
  for (int t = 0; t < 3; ++t) {
    cache.Put(FrameCache::SourceKey(FrameCache::Kind::kColor, 0, t), 0, NoiseColor(64, 48, t));
  }
  ColorImage color;
  EXPECT_TRUE(cache.Get(FrameCache::SourceKey(FrameCache::Kind::kColor, 0, 1), &color));
  EXPECT_FALSE(cache.Get(FrameCache::SourceKey(FrameCache::Kind::kColor, 0, 2), &color));
  EXPECT_EQ(cache.counts().stored, 2);
  EXPECT_EQ(cache.counts().not_stored, 1);
}

TEST(FrameCache, FileKeyIsTheFilesIdentityAndChangesWhenItIsRewritten) {
  const fs::path dir = TempDir();
  const fs::path file = dir / "frame.png";
  SaveColorPng(NoiseColor(8, 8, 1), file.string());
  const FrameCache::Key before = FrameCache::FileKey(FrameCache::Kind::kColor, file.string());
  EXPECT_TRUE(before.valid);
  EXPECT_TRUE(before == FrameCache::FileKey(FrameCache::Kind::kColor, file.string()));
  EXPECT_FALSE(before == FrameCache::FileKey(FrameCache::Kind::kGrey, file.string()));
  // The same file renamed is the same image (segmentation's masks are written under a temporary folder's name).
  const fs::path renamed = dir / "renamed.png";
  fs::rename(file, renamed);
  EXPECT_TRUE(before == FrameCache::FileKey(FrameCache::Kind::kColor, renamed.string()));
  SaveColorPng(NoiseColor(8, 9, 2), renamed.string());  // rewritten: another size and time
  EXPECT_FALSE(before == FrameCache::FileKey(FrameCache::Kind::kColor, renamed.string()));
  EXPECT_FALSE(FrameCache::FileKey(FrameCache::Kind::kColor, (dir / "absent.png").string()).valid);
  EXPECT_FALSE(FrameCache::SourceKey(FrameCache::Kind::kColor, 0, 1) ==
               FrameCache::SourceKey(FrameCache::Kind::kColor, 1, 0));
}

TEST(FrameCache, EpisodeLoadsDecodeOnceAndReturnTheSamePixels) {
  const Episode plain = OpenEpisode(testing::MakeSyntheticEpisode(3).string());
  Episode cached = plain;
  cached.frame_cache = std::make_shared<FrameCache>(kBudget);
  for (int pass = 0; pass < 2; ++pass) {
    for (int c = 0; c < plain.num_cameras(); ++c) {
      for (int t = 0; t < plain.num_frames(); ++t) {
        const RgbdFrame a = LoadFrame(plain, c, t), b = LoadFrame(cached, c, t);
        EXPECT_EQ(a.depth.data, b.depth.data);
        EXPECT_EQ(a.color.rgb, b.color.rgb);
        EXPECT_EQ(a.mask.data, b.mask.data);
        EXPECT_EQ(LoadFrameGrey(plain, c, t).data, LoadFrameGrey(cached, c, t).data);
      }
    }
  }
  const int64_t images = static_cast<int64_t>(plain.num_cameras()) * plain.num_frames();
  const FrameCache::Counts counts = cached.frame_cache->counts();
  EXPECT_EQ(counts.stored, 4 * images);  // depth, colour, mask and grey of each frame, decoded once
  EXPECT_EQ(counts.hits, 4 * images);    // and found on the second pass
}

TEST(FrameCache, APrefetchedImageIsNoHitUntilItIsAskedForAgain) {
  FrameCache cache(kBudget);
  const FrameCache::Key key = FrameCache::SourceKey(FrameCache::Kind::kColor, 0, 0);
  const ColorImage noise = NoiseColor(16, 8, 3);
  int decodes = 0;
  auto decode = [&] {
    ++decodes;
    return noise;
  };
  EXPECT_TRUE(cache.Prefetch<ColorImage>(key, 0, decode));
  EXPECT_TRUE(cache.Prefetch<ColorImage>(key, 0, decode));  // stored already: not decoded again
  EXPECT_EQ(decodes, 1);
  EXPECT_EQ(cache.GetOrDecode<ColorImage>(key, 0, decode).rgb, noise.rgb);
  EXPECT_EQ(cache.GetOrDecode<ColorImage>(key, 0, decode).rgb, noise.rgb);
  EXPECT_EQ(decodes, 1);
  // The counts of a pass that decoded it itself: stored once, found once.
  EXPECT_EQ(cache.counts().stored, 1);
  EXPECT_EQ(cache.counts().hits, 1);
  // A key that is not valid (no such file yet) is skipped; a failed decode or an image past the budget stops it.
  EXPECT_TRUE(cache.Prefetch<ColorImage>(FrameCache::FileKey(FrameCache::Kind::kColor, "/nonexistent.png"), 0, decode));
  const FrameCache::Key failing = FrameCache::SourceKey(FrameCache::Kind::kColor, 0, 1);
  EXPECT_FALSE(cache.Prefetch<ColorImage>(failing, 0, []() -> ColorImage { throw std::runtime_error("corrupt"); }));
  // ... and leaves the key to the pass, which decodes it (and would report the error) itself.
  EXPECT_EQ(cache.GetOrDecode<ColorImage>(failing, 0, decode).rgb, noise.rgb);
  FrameCache small(100);
  EXPECT_FALSE(small.Prefetch<ColorImage>(key, 0, decode));
  EXPECT_EQ(small.counts().not_stored, 1);
}

TEST(FrameCache, AThreadAskingForAnImageBeingDecodedWaitsForIt) {
  FrameCache cache(kBudget);
  const FrameCache::Key key = FrameCache::SourceKey(FrameCache::Kind::kDepth, 0, 0);
  DepthImage ramp;
  ramp.width = 8;
  ramp.height = 2;
  for (int i = 0; i < 16; ++i) ramp.data.push_back(static_cast<uint16_t>(i));
  std::promise<void> started, release;
  std::atomic<int> decodes{0};
  std::thread prefetch([&] {
    cache.Prefetch<DepthImage>(key, 0, [&] {
      ++decodes;
      started.set_value();
      release.get_future().wait();
      return ramp;
    });
  });
  started.get_future().wait();
  auto asked = std::async(std::launch::async, [&] {
    return cache.GetOrDecode<DepthImage>(key, 0, [&] {
      ++decodes;
      return DepthImage{};
    });
  });
  // Still waiting while the read-ahead decodes.
  EXPECT_EQ(asked.wait_for(std::chrono::milliseconds(50)), std::future_status::timeout);
  release.set_value();
  EXPECT_EQ(asked.get().data, ramp.data);
  prefetch.join();
  EXPECT_EQ(decodes.load(), 1);
}

TEST(FrameReadAhead, DecodesTheListedImagesOnceWithTheCountsOfThePassAlone) {
  const Episode plain = OpenEpisode(testing::MakeSyntheticEpisode(4).string());
  Episode ahead = plain, alone = plain;
  ahead.frame_cache = std::make_shared<FrameCache>(kBudget);
  alone.frame_cache = std::make_shared<FrameCache>(kBudget);
  std::vector<FrameRead> order;
  for (int t = 0; t < plain.num_frames(); ++t) {
    for (int c = 0; c < plain.num_cameras(); ++c) order.push_back({c, t, true, true, true});
  }
  // The pass reads while the read-ahead decodes (whichever gets to an image first decodes it).
  FrameReadAhead read_ahead(ahead, order);
  const int64_t images = static_cast<int64_t>(plain.num_cameras()) * plain.num_frames();
  for (int pass = 0; pass < 2; ++pass) {
    for (const FrameRead& read : order) {
      const RgbdFrame a = LoadFrame(plain, read.camera, read.frame_index);
      const RgbdFrame b = LoadFrame(ahead, read.camera, read.frame_index);
      LoadFrame(alone, read.camera, read.frame_index);
      EXPECT_EQ(a.depth.data, b.depth.data);
      EXPECT_EQ(a.color.rgb, b.color.rgb);
      EXPECT_EQ(a.mask.data, b.mask.data);
    }
  }
  read_ahead.Wait();
  const FrameCache::Counts with = ahead.frame_cache->counts(), without = alone.frame_cache->counts();
  EXPECT_EQ(with.stored, 3 * images);  // depth, colour and mask of each frame
  EXPECT_EQ(with.stored, without.stored);
  EXPECT_EQ(with.hits, without.hits);
  EXPECT_EQ(with.hits, 3 * images);  // the second pass
  EXPECT_EQ(with.stored_bytes, without.stored_bytes);
  // Nothing is read ahead without a cache; a frame the episode lacks is a bug.
  FrameReadAhead none(plain, order);
  none.Wait();
  EXPECT_THROW(FrameReadAhead(ahead, {{0, plain.num_frames()}}), InternalError);
}

}  // namespace
}  // namespace p4d

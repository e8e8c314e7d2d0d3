// A thread that decodes the images a pass is about to read into the episode's frame cache (geometry/frame_cache.h),
// in the pass's order, while the pass works on the frames before them: where a core is free, the pass finds its
// frames decoded instead of waiting for the PNG decoder (a quarter of `p4d annotate`'s time on one thread). The
// pixels are the same, each image is still decoded once (a pass asking for an image the read-ahead is decoding
// waits for it; the read-ahead skips what the pass decoded itself), and the frame cache's counts do not depend on
// which of the two decoded an image.
//
// Nothing is read ahead without a frame cache or for an episode read through a FrameSource (HDF5, bags: their
// readers are not made for two threads). The read-ahead stops at the first image the cache does not store (its
// budget: what is decoded past it would be decoded again) and at one that cannot be decoded (the pass then decodes
// it itself and reports the error). Where no core is free (a batch with a worker per core) it costs the same work
// as decoding in the pass, on another thread.
#pragma once

#include <atomic>
#include <thread>
#include <vector>

#include "geometry/episode.h"

namespace p4d {

class FrameReadAhead {
 public:
  // Starts decoding `order`'s images, first to last, into `episode`'s frame cache. The episode must outlive this.
  FrameReadAhead(const Episode& episode, std::vector<FrameRead> order);
  // Stops after the image being decoded and waits for the thread.
  ~FrameReadAhead();
  FrameReadAhead(const FrameReadAhead&) = delete;
  FrameReadAhead& operator=(const FrameReadAhead&) = delete;

  // Waits until every image is read ahead or the read-ahead stopped (tests).
  void Wait();

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace p4d

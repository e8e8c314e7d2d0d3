#include "geometry/read_ahead.h"

#include <utility>

#include "core/error.h"

namespace p4d {

FrameReadAhead::FrameReadAhead(const Episode& episode, std::vector<FrameRead> order) {
  for (const FrameRead& read : order) {
    P4D_CHECK(read.camera >= 0 && read.camera < episode.num_cameras() && read.frame_index >= 0 &&
                  read.frame_index < episode.num_frames(),
              "a read-ahead of a frame the episode does not have");
  }
  if (!episode.frame_cache || episode.frame_source || order.empty()) return;
  thread_ = std::thread([this, &episode, order = std::move(order)] {
    try {
      for (const FrameRead& read : order) {
        if (stop_.load(std::memory_order_relaxed) || !PrefetchFrame(episode, read)) return;
      }
    } catch (...) {  // out of memory, say: the pass decodes what was not read ahead, and meets the failure itself
    }
  });
}

FrameReadAhead::~FrameReadAhead() {
  stop_ = true;
  Wait();
}

void FrameReadAhead::Wait() {
  if (thread_.joinable()) thread_.join();
}

}  // namespace p4d

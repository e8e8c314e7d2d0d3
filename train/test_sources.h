// The training tests' episode: the bundled pick sample with its ground-truth tracks (not part of any library).
#pragma once

#include "core/test_util.h"
#include "train/windows.h"

namespace p4d::testing {

inline WindowSource PickSource() {
  return {Sample("tabletop_pick").string(), (Sample("tabletop_pick") / "gt_tracks.h5").string()};
}

}  // namespace p4d::testing

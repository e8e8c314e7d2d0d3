// The naive tracking baseline of the scoring table (`p4d eval --baseline flow`): single-camera optical-flow
// chaining lifted with depth — what a 2D tracker plus a depth map gives without any of the tracker's safeguards.
//
// Each query point is assigned the first camera (rig order) that sees it at its query frame (the queries'
// per-camera visibility when they have it, otherwise the first camera it projects into). In that camera alone its
// pixel is chained frame to frame with pyramidal Lucas-Kanade (21 px window, 3 levels, no forward-backward check),
// forward from the query frame and backward to frame 0, and lifted with the depth at the rounded pixel. The point is
// visible while the flow succeeds inside the image and the pixel has depth; once lost it stays lost, frozen at its
// last position. Points no camera sees at their query frame stay at their query position, hidden.
#pragma once

#include "core/progress.h"
#include "geometry/episode.h"
#include "tracks/tracks.h"

namespace p4d {

// Throws InputError when the queries' frame count differs from the episode's.
Tracks RunFlowChainingBaseline(const Episode& episode, const Tracks& queries, Progress* progress);

}  // namespace p4d

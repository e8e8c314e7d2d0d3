// Internal to segmentation (geometry/segment/segment.h): known bodies (KnownBodies, e.g. the robot from its model and
// joint positions). Any pixel whose world point lies within known_body_distance_m of a body's surface at that frame
// gets that body's value, before clustering: this separates the robot from the objects it touches.
#pragma once

#include "geometry/known_bodies.h"
#include "geometry/segment/scene_points.h"

namespace p4d::segment {

// Gives every pixel of `frame` (any pixel with depth, foreground or not: a robot base never moves) within
// known_body_distance_m of a known body's surface that body's value, 1 + its index in known->BodyNames().
void LabelKnownBodies(const SegmentInputs& inputs, KnownBodies* known, SegmentFrame* frame);

}  // namespace p4d::segment

// Internal to segmentation (geometry/segment/segment.h): the mask output. Sensor holes in a seen surface take the
// value around them (FillDepthHoles); each frame's masks are counted and written under a temporary folder per
// camera; instances seen in too few frames return to the background; when all frames are done the folders are
// renamed into place and masks.yaml written last. A marker file says the renames are under way, so that a run
// interrupted there is cleaned up and done again by the next. Existing masks are never overwritten.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "geometry/episode.h"
#include "geometry/image.h"
#include "geometry/segment/segment.h"

namespace p4d::segment {

// Pixels without depth (sensor holes, which gather at depth edges) cannot be labelled from depth. A hole that has
// depth on both sides within 3 pixels (along a row, a column or a diagonal) is a hole in a seen surface, not the
// edge of empty space: it takes the most common value (background included) of the nearest ring of pixels around
// it that have depth, so a body's mask does not shrink at its holes.
void FillDepthHoles(const DepthImage& depth_image, LabelImage* mask);

// Where the masks go, and what has been written so far.
struct MaskOutput {
  std::string out_folder;
  std::filesystem::path incomplete;  // the marker of a run moving its masks into place
  std::vector<std::filesystem::path> temp_folders;  // per camera: <out>/<camera>/mask.tmp
  std::vector<int64_t> foreground_pixels;           // per camera, over the frames written
  std::map<int, std::set<int>> frames_seen;         // per value, the frame indices it appears in
};

// Cleans up after a run of out_folder interrupted while moving its masks into place; throws InputError when a
// camera's mask folder or masks.yaml exists there (they are never overwritten).
MaskOutput PrepareOutput(const Episode& episode, const std::string& out_folder);
// Makes each camera's temporary mask folder (afresh; removed if the run fails).
void CreateTempFolders(const Episode& episode, MaskOutput* output);

// Counts each value's pixels (and the frames it is seen in) in frame f's masks — values not in *values yet are the
// single foreground value of a run without instances ("object", not rigid) — and writes the masks under the
// cameras' temporary folders.
void CountAndSave(const Episode& episode, int f, const std::vector<LabelImage>& masks, MaskOutput* output,
                  std::map<int, SegmentValue>* values);

// Instances seen in fewer than min_instance_frames frames are noise: their pixels return to the background (the
// saved masks are rewritten) and they leave the values.
void DropShortInstances(const Episode& episode, const SegmentOptions& options, MaskOutput* output,
                        std::map<int, SegmentValue>* values, SegmentSummary* summary);

// The finished output: the mask folders renamed into place, then masks.yaml of the values with pixels; the values
// and each camera's foreground fraction go into *summary.
void WriteOutput(const Episode& episode, const SegmentOptions& options, const std::map<int, SegmentValue>& values,
                 const MaskOutput& output, SegmentSummary* summary);

}  // namespace p4d::segment

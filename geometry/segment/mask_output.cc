#include "geometry/segment/mask_output.h"

#include <algorithm>
#include <cstdlib>

#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/frame_cache.h"
#include "geometry/frame_name.h"
#include "geometry/masks_file.h"

namespace p4d::segment {
namespace fs = std::filesystem;
namespace {

constexpr int kHoleReach = 3;  // FillDepthHoles: a hole has depth on both sides within this many pixels

// The mask file of frame index f.
std::string MaskName(const Episode& episode, int f) { return FrameFileName(episode.frames[f]); }

// Writes a mask and keeps its pixels in the episode's frame cache (when it has one: `p4d annotate`), under the
// written file's identity, which its folder's rename into place keeps: the later passes (short instances dropped,
// tracking, the overlays) find the mask there instead of decoding its PNG again.
void SaveMask(const Episode& episode, int camera, const LabelImage& mask, const std::string& path) {
  SaveLabelPng(mask, path, kPngCompressionFast);
  if (FrameCache* cache = episode.frame_cache.get()) {
    cache->Put(FrameCache::FileKey(FrameCache::Kind::kLabel, path), camera, mask);
  }
}

LabelImage LoadMask(const Episode& episode, int camera, const std::string& path) {
  FrameCache* cache = episode.frame_cache.get();
  if (!cache) return LoadLabelImage(path);
  return cache->GetOrDecode<LabelImage>(FrameCache::FileKey(FrameCache::Kind::kLabel, path), camera,
                                        [&] { return LoadLabelImage(path); });
}

}  // namespace

void FillDepthHoles(const DepthImage& depth_image, LabelImage* mask) {
  const int width = mask->width, height = mask->height;
  const std::vector<uint16_t> labelled = mask->data;
  const std::vector<uint16_t>& depth = depth_image.data;
  auto has_depth = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < width && y < height && depth[static_cast<size_t>(y) * width + x] != 0;
  };
  // Only holes with a labelled pixel within reach can change (a vote among background pixels keeps 0).
  cv::Mat labelled_near(height, width, CV_8UC1);
  for (size_t i = 0; i < labelled.size(); ++i) labelled_near.data[i] = labelled[i] != 0 ? 1 : 0;
  cv::dilate(labelled_near, labelled_near,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * kHoleReach + 1, 2 * kHoleReach + 1)));
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      if (depth[i] != 0 || !labelled_near.data[i]) continue;
      bool enclosed = false;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}, std::pair{1, -1}}) {
        bool plus = false, minus = false;
        for (int r = 1; r <= kHoleReach; ++r) {
          plus = plus || has_depth(u + r * dx, v + r * dy);
          minus = minus || has_depth(u - r * dx, v - r * dy);
        }
        enclosed = enclosed || (plus && minus);
      }
      if (!enclosed) continue;
      for (int r = 1; r <= kHoleReach; ++r) {
        std::map<uint16_t, int> votes;
        for (int y = v - r; y <= v + r; ++y) {
          for (int x = u - r; x <= u + r; ++x) {
            if (std::max(std::abs(x - u), std::abs(y - v)) != r || !has_depth(x, y)) continue;
            ++votes[labelled[static_cast<size_t>(y) * width + x]];
          }
        }
        if (votes.empty()) continue;
        int best = 0;
        for (const auto& [value, count] : votes) {
          if (count > best) {
            best = count;
            mask->data[i] = value;
          }
        }
        break;
      }
    }
  }
}

MaskOutput PrepareOutput(const Episode& episode, const std::string& out_folder) {
  MaskOutput output;
  output.out_folder = out_folder;
  output.incomplete = fs::path(out_folder) / ".p4d_segment_incomplete";
  // An earlier run stopped while moving its finished masks into place: they are ours and incomplete as a set.
  if (fs::exists(output.incomplete)) {
    for (const RigCamera& camera : episode.rig.cameras) fs::remove_all(fs::path(out_folder) / camera.name / "mask");
    fs::remove(fs::path(out_folder) / "masks.yaml");
    fs::remove(output.incomplete);
  }
  for (const RigCamera& camera : episode.rig.cameras) {
    if (fs::exists(fs::path(out_folder) / camera.name / "mask")) {
      throw InputError((fs::path(out_folder) / camera.name / "mask").string(), "masks",
                       "no masks there yet (existing masks are never overwritten)", "a mask folder");
    }
  }
  if (fs::exists(fs::path(out_folder) / "masks.yaml")) {
    throw InputError((fs::path(out_folder) / "masks.yaml").string(), "masks.yaml",
                     "no masks.yaml there yet (it is never overwritten)", "a file");
  }
  return output;
}

void CreateTempFolders(const Episode& episode, MaskOutput* output) {
  for (const RigCamera& camera : episode.rig.cameras) {
    output->temp_folders.push_back(fs::path(output->out_folder) / camera.name / "mask.tmp");
    fs::remove_all(output->temp_folders.back());
    CreateOutputFolders(output->temp_folders.back().string());  // removed if the run fails
  }
  output->foreground_pixels.assign(episode.num_cameras(), 0);
}

void CountAndSave(const Episode& episode, int f, const std::vector<LabelImage>& masks, MaskOutput* output,
                  std::map<int, SegmentValue>* values) {
  std::map<int, std::set<int>>& frames_seen = output->frames_seen;
  for (int c = 0; c < episode.num_cameras(); ++c) {
    std::set<uint16_t> seen;
    for (uint16_t value : masks[c].data) {
      if (value == 0) continue;
      seen.insert(value);
      ++output->foreground_pixels[c];
      auto it = values->find(value);
      if (it == values->end()) {  // the single foreground value (no instances)
        it = values->emplace(value, SegmentValue{}).first;
        it->second.value = value;
        it->second.label = "object";
        it->second.rigid = false;
        it->second.first_frame = f;
      }
      ++it->second.pixels;
      if (it->second.first_frame < 0) it->second.first_frame = f;
    }
    for (uint16_t value : seen) frames_seen[value].insert(f);
    SaveMask(episode, c, masks[c], (output->temp_folders[c] / MaskName(episode, f)).string());
  }
  for (auto& [value, frames] : frames_seen) (*values)[value].frames = static_cast<int>(frames.size());
}

void DropShortInstances(const Episode& episode, const SegmentOptions& options, MaskOutput* output,
                        std::map<int, SegmentValue>* values, SegmentSummary* summary) {
  std::set<int> dropped;
  for (const auto& [value, v] : *values) {
    if (v.label == "object" && v.pixels > 0 && v.frames < options.min_instance_frames) dropped.insert(value);
  }
  if (dropped.empty()) return;
  // Only the frames a dropped value appears in change: the others' masks are not read again.
  std::set<int> frames;
  for (int value : dropped) {
    const std::set<int>& seen = output->frames_seen.at(value);
    frames.insert(seen.begin(), seen.end());
  }
  for (int f : frames) {
    for (int c = 0; c < episode.num_cameras(); ++c) {
      const std::string path = (output->temp_folders[c] / MaskName(episode, f)).string();
      LabelImage mask = LoadMask(episode, c, path);
      bool changed = false;
      for (uint16_t& value : mask.data) {
        if (value != 0 && dropped.count(value)) {
          value = 0;
          --output->foreground_pixels[c];
          changed = true;
        }
      }
      if (changed) SaveMask(episode, c, mask, path);
    }
  }
  for (int value : dropped) values->erase(value);
  summary->dropped_short_instances = static_cast<int>(dropped.size());
}

void WriteOutput(const Episode& episode, const SegmentOptions& options, const std::map<int, SegmentValue>& values,
                 const MaskOutput& output, SegmentSummary* summary) {
  const fs::path& incomplete = output.incomplete;
  const std::string& out_folder = output.out_folder;
  MasksFile masks_file;
  masks_file.comment = "written by p4d segment: known bodies, then instances (rigid: moves as one body)";
  for (const auto& [value, v] : values) {
    if (v.pixels == 0) continue;
    MaskValueInfo info;
    info.value = value;
    info.label = v.label == "robot" ? MaskLabel::kRobot : MaskLabel::kObject;
    info.body = v.body;
    info.rigid = v.rigid;
    info.first_frame = v.first_frame;
    info.pixels = v.pixels;
    if (v.label == "object" && options.instances) info.rigid_overlap = v.rigid_overlap;
    masks_file.values.push_back(info);
    summary->values.push_back(v);
  }
  WriteFileAtomically(incomplete.string(), "p4d segment is moving its masks into place\n");
  for (int c = 0; c < episode.num_cameras(); ++c) {
    CommitFolder(output.temp_folders[c].string(),
                 (fs::path(out_folder) / episode.rig.cameras[c].name / "mask").string());
    const RigCamera& camera = episode.rig.cameras[c];
    summary->foreground_fraction.push_back(static_cast<double>(output.foreground_pixels[c]) /
                                           (static_cast<double>(camera.intrinsics.width) * camera.intrinsics.height *
                                            episode.num_frames()));
  }
  WriteMasksFile(masks_file, (fs::path(out_folder) / "masks.yaml").string());
  fs::remove(incomplete);
}

}  // namespace p4d::segment

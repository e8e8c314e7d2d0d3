#include "geometry/segment/segment.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>

#include <octomap/OcTree.h>
#include <opencv2/imgproc.hpp>
#include <pcl/console/print.h>

#include "core/error.h"
#include "geometry/camera.h"
#include "geometry/read_ahead.h"
#include "geometry/image.h"
#include "geometry/segment/fixed_background.h"
#include "geometry/segment/free_space.h"
#include "geometry/segment/instances.h"
#include "geometry/segment/known_body_masks.h"
#include "geometry/segment/mask_output.h"
#include "geometry/segment/moving_background.h"
#include "geometry/segment/scene_points.h"
#include "geometry/segment/table_plane.h"

namespace p4d {

void SegmentOptions::Check() const {
  CheckFields(*this, "SegmentOptions");
  CheckOption(max_depth_m > min_depth_m, "SegmentOptions", "max_depth_m", max_depth_m, "must be > min_depth_m");
  CheckOption(cluster_tolerance_m > voxel_size_m, "SegmentOptions", "cluster_tolerance_m", cluster_tolerance_m,
              "must be > voxel_size_m");
}

namespace segment {
namespace {

constexpr double kForegroundNoiseSigmas = 3;  // a moving camera's foreground margin widens by this many sigma

// What the frames are segmented against: the per-pixel background depth of fixed cameras, the occupancy map of the
// static scene (cameras segmented through it), and the table plane.
struct StaticScene {
  std::vector<bool> use_octomap;                 // per camera
  std::vector<std::unique_ptr<MovingBackground>> moving;  // per moving camera segmented by depth, else null
  std::vector<std::vector<double>> background_m;  // per fixed camera: background depth per pixel, metres, 0 = none
  StaticMap map;
  TablePlane table;
};
// The static scene (see StaticScene): fixed cameras' background depth over the model frames; the occupancy map
// from the fixed cameras' backgrounds, or from the first octomap_frames of every camera when all of them move, with
// the freed space; the table plane fitted to the static scene's cloud.
void BuildStaticScene(const Episode& episode, const SegmentOptions& options, const std::vector<RayTable>& rays,
                      int model_frames, StaticScene* scene, SegmentSummary* summary, Progress* progress) {
  const int num_cameras = episode.num_cameras(), frames = episode.num_frames();
  const std::vector<bool>& use_octomap = scene->use_octomap;
  const bool need_octomap = std::find(use_octomap.begin(), use_octomap.end(), true) != use_octomap.end();
  bool any_fixed = false;
  for (const RigCamera& camera : episode.rig.cameras) any_fixed = any_fixed || !camera.is_moving();
  std::vector<std::vector<double>>& background_m = scene->background_m;
  StaticMap& static_map = scene->map;
  background_m.resize(num_cameras);
  scene->moving.resize(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    if (!episode.rig.cameras[c].is_moving()) {
      background_m[c] = BackgroundDepth(episode, c, options, model_frames, progress);
    } else if (!use_octomap[c]) {
      const MovingBackgroundOptions moving{options.moving_reference_frames, options.moving_quantile,
                                           options.moving_window_px, options.min_depth_m, options.max_depth_m};
      scene->moving[c] = std::make_unique<MovingBackground>(episode, c, rays[c], moving);
      summary->depth_noise_at_1m_m.push_back(scene->moving[c]->noise().at_1m_m);
      summary->depth_noise_floor_m.push_back(scene->moving[c]->noise().floor_m);
      continue;
    }
    summary->depth_noise_at_1m_m.push_back(0);
    summary->depth_noise_floor_m.push_back(0);
  }
  Cloud::Ptr static_cloud(new Cloud);
  Eigen::Vector3d camera_centroid = Eigen::Vector3d::Zero();
  {
    VoxelCloud grid;
    auto add_static = [&](const std::vector<double>& depth_m, int c, const Eigen::Isometry3d& world_from_camera) {
      ForEachPixelPoint(rays[c], world_from_camera, 2, options, [&](size_t i) { return depth_m[i]; },
                        [&](int, int, size_t, const Eigen::Vector3d& p) { grid.Add(p, 2 * options.voxel_size_m); });
      if (static_map.tree) InsertDepth(depth_m, rays[c], world_from_camera, options, static_map.tree.get());
    };
    if (need_octomap) static_map.tree = std::make_unique<octomap::OcTree>(options.octomap_resolution_m);
    for (int c = 0; c < num_cameras; ++c) {
      const RigCamera& camera = episode.rig.cameras[c];
      camera_centroid += camera.WorldFromCamera(episode.frames[0]).translation() / num_cameras;
      if (any_fixed) {
        if (!camera.is_moving()) add_static(background_m[c], c, *camera.static_world_from_camera);
        continue;
      }
      // Every camera moves: the first frames of all of them are the static scene.
      for (int f = 0; f < std::min(frames, options.octomap_frames); ++f) {
        const DepthImage depth = LoadFrameDepth(episode, c, f);
        std::vector<double> depth_m(depth.data.size());
        for (size_t i = 0; i < depth_m.size(); ++i) depth_m[i] = depth.data[i] * camera.depth_scale_m;
        add_static(depth_m, c, camera.WorldFromCamera(episode.frames[f]));
      }
    }
    if (static_map.tree) {
      static_map.tree->updateInnerOccupancy();
      static_map.Finish();
      if (options.octomap_freed) {
        FindFreedSpace(episode, rays, use_octomap, options, &static_map, progress);
        summary->octomap_freed_voxels = static_cast<int64_t>(static_map.freed.size());
      }
      for (auto it = static_map.tree->begin_leafs(), end = static_map.tree->end_leafs(); it != end; ++it) {
        summary->octomap_voxels += static_map.tree->isNodeOccupied(*it);
      }
    }
    static_cloud = grid.Centroids();
  }
  if (options.instances) scene->table = FitTablePlane(static_cloud, options, camera_centroid);
  summary->plane_found = scene->table.found;
  const Eigen::Vector4d& plane = scene->table.plane;
  if (scene->table.found) summary->plane = {plane[0], plane[1], plane[2], plane[3]};
}

// A moving camera's foreground at frame f: pixels in front of the background its reference frames give, by more
// than margin_m + margin_rel x depth + 3 sigma of the depth noise measured against that background.
void MovingForeground(const MovingBackground& moving, const SegmentOptions& options, int f, const DepthImage& depth,
                      double depth_scale_m, cv::Mat* foreground) {
  const cv::Mat background = moving.At(f);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const double z = depth.at(u, v) * depth_scale_m;
      if (z < options.min_depth_m || z > options.max_depth_m) continue;
      const double b = background.at<float>(v / 2, u / 2);
      if (b <= 0) continue;  // no reference saw that part of the scene: unknown, not foreground
      const double limit =
          b - options.margin_m - options.margin_rel * b - kForegroundNoiseSigmas * moving.noise().Sigma(b);
      if (z < limit) foreground->at<uint8_t>(v, u) = 1;
    }
  }
}

// Camera c's foreground at frame f: pixels in front of the background depth, or in space the occupancy map saw
// free; opened by opening_px.
cv::Mat Foreground(const Episode& episode, const SegmentOptions& options, const StaticScene& scene,
                   const RayTable& rays, int c, int f, const DepthImage& depth, const cv::Mat& kernel) {
  const RigCamera& camera = episode.rig.cameras[c];
  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  const size_t pixels = static_cast<size_t>(width) * height;
  const Eigen::Isometry3d world_from_camera = camera.WorldFromCamera(episode.frames[f]);
  cv::Mat m(height, width, CV_8UC1, cv::Scalar(0));
  if (scene.moving[c] != nullptr) {
    MovingForeground(*scene.moving[c], options, f, depth, camera.depth_scale_m, &m);
    if (options.opening_px > 0) cv::morphologyEx(m, m, cv::MORPH_OPEN, kernel);
    return m;
  }
  for (size_t i = 0; i < pixels; ++i) {
    if (depth.data[i] == 0) continue;
    const double z = depth.data[i] * camera.depth_scale_m;
    if (z < options.min_depth_m || z > options.max_depth_m) continue;
    if (scene.use_octomap[c]) {
      Eigen::Vector3d p;
      const int u = static_cast<int>(i % width), v = static_cast<int>(i / width);
      if (PixelPoint(rays, world_from_camera, u, v, z, &p) && scene.map.SeenFree(p)) m.data[i] = 1;
    } else {
      if (z < FixedForegroundLimit(scene.background_m[c][i], options)) m.data[i] = 1;
    }
  }
  if (options.opening_px > 0) cv::morphologyEx(m, m, cv::MORPH_OPEN, kernel);
  return m;
}

}  // namespace
}  // namespace segment

SegmentSummary RunSegment(const Episode& episode, const SegmentOptions& options, KnownBodies* known,
                          const std::string& out_folder, Progress* progress) {
  using namespace segment;  // the steps, geometry/segment/*.h
  options.Check();
  // Library code never prints: PCL's registration and segmentation report to the console ("Not enough
  // correspondences") for outcomes this stage counts itself.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  const int num_cameras = episode.num_cameras(), frames = episode.num_frames();
  MaskOutput output = PrepareOutput(episode, out_folder);
  StaticScene scene;
  scene.use_octomap.assign(num_cameras, options.foreground == ForegroundMethod::kOctomap);
  const bool need_octomap =
      std::find(scene.use_octomap.begin(), scene.use_octomap.end(), true) != scene.use_octomap.end();
  const int model_frames = std::min(frames, options.max_model_frames);
  SegmentSummary summary;
  summary.frames = frames;
  summary.model_frames = model_frames;
  int64_t model_steps = 0;
  for (int c = 0; c < num_cameras; ++c) model_steps += episode.rig.cameras[c].is_moving() ? 0 : model_frames;
  if (need_octomap && options.octomap_freed) model_steps += frames;
  ProgressStart(progress, "segment", model_steps + frames);

  std::vector<RayTable> rays;
  for (const RigCamera& camera : episode.rig.cameras) rays.push_back(RayTable::Compute(camera.intrinsics));
  const SegmentInputs inputs{episode, options, rays};
  // The depth images in the order the passes read them (the fixed cameras' model frames, then every frame),
  // decoded ahead on a thread of their own (geometry/read_ahead.h).
  std::vector<FrameRead> order;
  for (int c = 0; c < num_cameras; ++c) {
    if (episode.rig.cameras[c].is_moving()) continue;
    for (int k = 0; k < model_frames; ++k) order.push_back({c, ModelFrame(k, frames, model_frames)});
  }
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < num_cameras; ++c) order.push_back({c, f});
  }
  const FrameReadAhead read_ahead(episode, std::move(order));
  BuildStaticScene(episode, options, rays, model_frames, &scene, &summary, progress);

  // ---- per frame: foreground, known bodies, instances ----
  std::vector<std::string> body_names = known != nullptr ? known->BodyNames() : std::vector<std::string>{};
  const int num_bodies = static_cast<int>(body_names.size());
  std::map<int, SegmentValue> values;  // by value
  for (int b = 0; b < num_bodies; ++b) {
    SegmentValue& value = values[1 + b];
    value.value = 1 + b;
    value.label = "robot";
    value.body = body_names[b];
    value.first_frame = -1;
  }
  InstanceLabeller instances(1 + num_bodies);
  CreateTempFolders(episode, &output);
  for (int c = 0; c < num_cameras; ++c) {
    summary.cameras.push_back(episode.rig.cameras[c].name);
    summary.foreground_method.push_back(scene.use_octomap[c]            ? "octomap"
                                        : scene.moving[c] != nullptr ? "moving depth"
                                                                     : "depth");
    int64_t with_background = 0;
    for (double z : scene.background_m[c]) with_background += z > 0;
    summary.background_valid_fraction.push_back(
        scene.background_m[c].empty() ? 0 : static_cast<double>(with_background) / scene.background_m[c].size());
  }
  const cv::Mat kernel = cv::getStructuringElement(
      cv::MORPH_ELLIPSE, cv::Size(2 * options.opening_px + 1, 2 * options.opening_px + 1));
  for (int f = 0; f < frames; ++f) {
    SegmentFrame frame;
    frame.f = f;
    frame.masks.resize(num_cameras);
    frame.depths.resize(num_cameras);
    frame.foreground.resize(num_cameras);
    for (int c = 0; c < num_cameras; ++c) {
      const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
      frame.depths[c] = LoadFrameDepth(episode, c, f);
      frame.foreground[c] = Foreground(episode, options, scene, rays[c], c, f, frame.depths[c], kernel);
      frame.masks[c].width = k.width;
      frame.masks[c].height = k.height;
      frame.masks[c].data.assign(static_cast<size_t>(k.width) * k.height, 0);
    }
    // Known bodies first: any pixel on their surface, foreground or not (a robot base never moves).
    if (known != nullptr) LabelKnownBodies(inputs, known, &frame);
    if (!options.instances) {
      // One value for the rest of the foreground, after the known bodies' values.
      for (int c = 0; c < num_cameras; ++c) {
        LabelImage& mask = frame.masks[c];
        for (size_t i = 0; i < mask.data.size(); ++i) {
          if (mask.data[i] == 0 && frame.foreground[c].data[i]) mask.data[i] = static_cast<uint16_t>(1 + num_bodies);
        }
      }
    } else {
      LabelInstances(inputs, scene.table, &frame, &instances, &values, &summary);
    }
    for (int c = 0; c < num_cameras; ++c) FillDepthHoles(frame.depths[c], &frame.masks[c]);
    CountAndSave(episode, f, frame.masks, &output, &values);
    ProgressAdvance(progress);
  }
  instances.Finish(options, &values);
  if (options.instances) DropShortInstances(episode, options, &output, &values, &summary);
  WriteOutput(episode, options, values, output, &summary);
  ProgressFinish(progress);
  return summary;
}

}  // namespace p4d

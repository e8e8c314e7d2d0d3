#include "geometry/segment/segment.h"

#include <filesystem>
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "geometry/camera.h"
#include "geometry/rig.h"
#include "geometry/synthetic/synthetic_scene.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

// The synthetic scene written with its exact instance masks (`truth`) and again without masks (`bare`: links to
// the same images), so that RunSegment can be checked against the truth.
struct SceneFolders {
  fs::path truth, bare;
};

SceneFolders WriteScene(int num_frames) {
  const fs::path root = testing::TempDir();
  SyntheticSceneOptions options;
  options.num_frames = num_frames;
  options.num_track_points = 0;
  const SyntheticScene scene(options);
  SceneFolders folders{root / "truth", root / "bare"};
  WriteSyntheticEpisode(scene, folders.truth.string(), nullptr);
  fs::create_directories(folders.bare);
  fs::copy_file(folders.truth / "rig.yaml", folders.bare / "rig.yaml");
  for (const RigCamera& camera : scene.rig().cameras) {
    fs::create_directories(folders.bare / camera.name);
    fs::create_directory_symlink(folders.truth / camera.name / "rgb", folders.bare / camera.name / "rgb");
    fs::create_directory_symlink(folders.truth / camera.name / "depth", folders.bare / camera.name / "depth");
  }
  return folders;
}

// Pixels per (true value, segmented value), over all cameras and frames.
std::map<std::pair<int, int>, int64_t> Confusion(const Episode& truth, const Episode& segmented) {
  std::map<std::pair<int, int>, int64_t> counts;
  for (int c = 0; c < truth.num_cameras(); ++c) {
    for (int f = 0; f < truth.num_frames(); ++f) {
      const LabelImage a = LoadLabelImage(truth.files[c][f].mask);
      const LabelImage b = LoadLabelImage(segmented.files[c][f].mask);
      for (size_t i = 0; i < a.data.size(); ++i) ++counts[{a.data[i], b.data[i]}];
    }
  }
  return counts;
}

TEST(RunSegment, FindsTheBoxAndTheSphereAsSeparateRigidInstances) {
  const SceneFolders folders = WriteScene(12);
  const SegmentSummary summary =
      RunSegment(OpenEpisode(folders.bare.string()), SegmentOptions{}, nullptr, folders.bare.string(), nullptr);
  // The table (z = 0, normal +z) is the static scene's plane.
  ASSERT_TRUE(summary.plane_found);
  EXPECT_NEAR(summary.plane[2], 1.0, 1e-3);
  EXPECT_NEAR(summary.plane[3], 0.0, 2e-3);
  const Episode truth = OpenEpisode(folders.truth.string());
  const Episode segmented = OpenEpisode(folders.bare.string());
  ASSERT_FALSE(segmented.masks_yaml.empty());
  const auto counts = Confusion(truth, segmented);
  // Each body is mostly one segmented value, and the two values differ.
  std::map<int, std::pair<int, int64_t>> best;  // true value -> (segmented value, pixels)
  std::map<int, int64_t> total;
  for (const auto& [pair, n] : counts) {
    total[pair.first] += n;
    if (pair.second != 0 && n > best[pair.first].second) best[pair.first] = {pair.second, n};
  }
  for (int body : {1, 2}) {
    SCOPED_TRACE(body);
    EXPECT_GT(static_cast<double>(best[body].second) / total[body], 0.75);  // 0.82 and 0.85 (edges are left out)
  }
  EXPECT_NE(best[1].first, best[2].first);
  // Almost nothing of the table is foreground.
  EXPECT_LT(static_cast<double>(total[0] - counts.at({0, 0})) / total[0], 0.005);
  for (const SegmentValue& v : summary.values) {
    if (v.value == best[1].first || v.value == best[2].first) {
      EXPECT_TRUE(v.rigid) << v.value;
      EXPECT_EQ(v.label, "object");
    }
  }
}

// A known body: the sphere's true surface (lifted from the true masks), standing in for a robot model.
class TrueSphere : public KnownBodies {
 public:
  explicit TrueSphere(const Episode& truth) : truth_(truth) {}
  std::vector<std::string> BodyNames() const override { return {"sphere"}; }
  void SurfaceAt(int f, std::vector<Eigen::Vector3f>* points, std::vector<int>* body) override {
    points->clear();
    body->clear();
    for (int c = 0; c < truth_.num_cameras(); ++c) {
      const RigCamera& camera = truth_.rig.cameras[c];
      const RayTable rays = RayTable::Compute(camera.intrinsics);
      const RgbdFrame frame = LoadFrame(truth_, c, f);
      for (int v = 0; v < camera.intrinsics.height; ++v) {
        for (int u = 0; u < camera.intrinsics.width; ++u) {
          const size_t i = static_cast<size_t>(v) * camera.intrinsics.width + u;
          if (frame.mask.data[i] != 2 || frame.depth.data[i] == 0) continue;
          const double z = frame.depth.data[i] * camera.depth_scale_m;
          points->push_back((camera.WorldFromCamera(truth_.frames[f]) *
                             Eigen::Vector3d(rays.x(u, v) * z, rays.y(u, v) * z, z)).cast<float>());
          body->push_back(0);
        }
      }
    }
  }

 private:
  const Episode& truth_;
};

TEST(RunSegment, KnownBodiesTakeTheirPixelsBeforeClustering) {
  const SceneFolders folders = WriteScene(8);
  const Episode truth = OpenEpisode(folders.truth.string());
  TrueSphere sphere(truth);
  const SegmentSummary summary =
      RunSegment(OpenEpisode(folders.bare.string()), SegmentOptions{}, &sphere, folders.bare.string(), nullptr);
  ASSERT_FALSE(summary.values.empty());
  EXPECT_EQ(summary.values[0].value, 1);
  EXPECT_EQ(summary.values[0].label, "robot");
  EXPECT_EQ(summary.values[0].body, "sphere");
  const auto counts = Confusion(truth, OpenEpisode(folders.bare.string()));
  int64_t sphere_total = 0;
  for (const auto& [pair, n] : counts) sphere_total += pair.first == 2 ? n : 0;
  EXPECT_GT(static_cast<double>(counts.at({2, 1})) / sphere_total, 0.99);
  // The box is not the sphere.
  EXPECT_EQ(counts.count({1, 1}), 0u);
}

// Pixels of the box (true value 1) and the sphere (2) that get some segmented value, over all frames.
double Recall(const std::map<std::pair<int, int>, int64_t>& counts, int body) {
  int64_t hit = 0, total = 0;
  for (const auto& [pair, n] : counts) {
    if (pair.first != body) continue;
    total += n;
    hit += pair.second != 0 ? n : 0;
  }
  return static_cast<double>(hit) / total;
}

TEST(RunSegment, OctoMapOfMovingCamerasCountsFreedSpaceAsFree) {
  // The same scene with its cameras declared moving (a pose per frame, all equal): no per-pixel background model,
  // the static map comes from the first frames, in which the box and the sphere already stand — until later
  // frames see through where they stood.
  const SceneFolders folders = WriteScene(12);
  Rig rig = ReadRig((folders.bare / "rig.yaml").string());
  const Episode truth = OpenEpisode(folders.truth.string());
  for (RigCamera& camera : rig.cameras) {
    for (int64_t frame : truth.frames) camera.world_from_camera_per_frame[frame] = *camera.static_world_from_camera;
    camera.static_world_from_camera.reset();
    camera.poses_file = camera.name + "_poses.txt";
  }
  WriteRig(rig, (folders.bare / "rig.yaml").string());
  SegmentOptions options;
  options.foreground = ForegroundMethod::kOctomap;
  options.octomap_freed = false;
  const SegmentSummary without = RunSegment(OpenEpisode(folders.bare.string()), options, nullptr,
                                            folders.bare.string(), nullptr);
  EXPECT_EQ(without.foreground_method[0], "octomap");
  const auto counts_without = Confusion(truth, OpenEpisode(folders.bare.string()));
  for (const RigCamera& camera : rig.cameras) fs::remove_all(folders.bare / camera.name / "mask");
  fs::remove(folders.bare / "masks.yaml");
  options.octomap_freed = true;
  const SegmentSummary with = RunSegment(OpenEpisode(folders.bare.string()), options, nullptr,
                                         folders.bare.string(), nullptr);
  EXPECT_GT(with.octomap_freed_voxels, 100);
  const auto counts_with = Confusion(truth, OpenEpisode(folders.bare.string()));
  // Box 0.36 -> 0.77, sphere 0.56 -> 0.88 when measured; the table stays background.
  EXPECT_GT(Recall(counts_with, 1), 0.7);
  EXPECT_GT(Recall(counts_with, 2), 0.8);
  EXPECT_GT(Recall(counts_with, 1), Recall(counts_without, 1) + 0.2);
  EXPECT_LT(static_cast<double>(counts_with.count({0, 1}) ? counts_with.at({0, 1}) : 0) / counts_with.at({0, 0}),
            0.001);
}

TEST(RunSegment, RefusesExistingMasksRedoesAnInterruptedRunAndChecksOptions) {
  const SceneFolders folders = WriteScene(4);
  EXPECT_INPUT_ERROR(
      RunSegment(OpenEpisode(folders.truth.string()), SegmentOptions{}, nullptr, folders.truth.string(), nullptr),
      "truth/cam0/mask: masks: expected no masks there yet (existing masks are never overwritten), found a mask folder");
  // A run interrupted while moving its masks into place leaves a marker: the next run cleans up and redoes it.
  const SegmentSummary first =
      RunSegment(OpenEpisode(folders.bare.string()), SegmentOptions{}, nullptr, folders.bare.string(), nullptr);
  EXPECT_INPUT_ERROR(
      RunSegment(OpenEpisode(folders.bare.string()), SegmentOptions{}, nullptr, folders.bare.string(), nullptr),
      "bare/cam0/mask: masks: expected no masks there yet");
  { std::ofstream(folders.bare / ".p4d_segment_incomplete") << "interrupted\n"; }
  const SegmentSummary again =
      RunSegment(OpenEpisode(folders.bare.string()), SegmentOptions{}, nullptr, folders.bare.string(), nullptr);
  EXPECT_EQ(again.values.size(), first.values.size());
  EXPECT_FALSE(fs::exists(folders.bare / ".p4d_segment_incomplete"));
  SegmentOptions bad;
  bad.cluster_tolerance_m = bad.voxel_size_m;
  EXPECT_INPUT_ERROR(bad.Check(), "SegmentOptions.cluster_tolerance_m = 0.005 (must be > voxel_size_m)");
}

}  // namespace
}  // namespace p4d

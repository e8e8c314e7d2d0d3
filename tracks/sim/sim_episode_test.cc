#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"
#include "geometry/episode.h"
#include "tracks/sim/sim_episode.h"
#include "tracks/sim/sim_script.h"
#include "tracks/sim/sim_tracks.h"

namespace p4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

const std::string kModel = "tracks/sim/testdata/gripper_drawer.xml";

// The gripper carries the cube from x = 0.2 towards the drawer, which it pulls open.
SimStateSequence Demo(SimModel* model) {
  SimMotionScript script;
  script.fps = 10;
  script.keyframes = {{0.0, {{"gx", 0.2}, {"gz", -0.25}}}, {0.5, {{"gx", 0.2}, {"gz", -0.25}}},
                      {1.5, {{"gx", -0.1}, {"gz", 0.0}}}};
  script.grasps = {{"cube", "gripper", 0.5, 1.5}};
  return RunMotionScript(model, script);
}

// The whole chain — intrinsics from fovy, MuJoCo's camera axes, the bottom-up flip, the z-buffer formula, the
// depth PNG scale, the rig file — checked at once: lifting a ground-truth point's pixel from the written episode
// lands on the point.
TEST(SimEpisode, RenderedDepthLiftsOntoGroundTruthPoints) {
  const fs::path dir = TempDir();
  auto model = SimModel::Load(kModel, {});
  const SimStateSequence states = Demo(model.get());
  SimEpisodeOptions options;
  options.render.width = 160;
  options.render.height = 120;
  const SimEpisodeSummary summary = RunSimulateRender(model.get(), states, (dir / "episode").string(), options, nullptr);
  EXPECT_EQ(summary.num_frames, states.size());
  EXPECT_EQ(summary.frames_rendered, states.size());

  SimTracksOptions tracks_options;
  tracks_options.render = options.render;
  tracks_options.sampling.num_points = 300;
  tracks_options.sampling.robot_share = 0;
  const SimTracksResult gt = RunSimulateTracks(model.get(), states, tracks_options, nullptr);

  const Episode episode = OpenEpisode((dir / "episode").string());
  ASSERT_EQ(episode.num_frames(), states.size());
  ASSERT_EQ(episode.num_cameras(), 2);
  EXPECT_FALSE(episode.rig.cameras[0].is_moving());  // "front", fixed in the world
  EXPECT_TRUE(episode.rig.cameras[1].is_moving());   // "wrist", on the gripper: per-frame poses
  EXPECT_TRUE(fs::exists(dir / "episode" / "wrist_poses.txt"));
  int checked = 0;
  std::vector<double> errors;
  for (int c = 0; c < 2; ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    for (int f : {0, 7, 15}) {
      const RgbdFrame frame = LoadFrame(episode, c, f);
      const Eigen::Isometry3d world_from_camera = camera.WorldFromCamera(episode.frames[f]);
      for (int i = 0; i < gt.tracks.num_points; ++i) {
        if (!gt.tracks.is_visible_in(c, f, i)) continue;
        const Eigen::Vector3d point = gt.tracks.point(f, i).cast<double>();
        const Eigen::Vector3d in_camera = world_from_camera.inverse() * point;
        const double u = camera.intrinsics.fx * in_camera.x() / in_camera.z() + camera.intrinsics.cx;
        const double v = camera.intrinsics.fy * in_camera.y() / in_camera.z() + camera.intrinsics.cy;
        // Depth interpolated bilinearly at the point's sub-pixel position (pixel centres at integers), where the
        // four neighbours lie on one smooth surface: exact for the planar faces up to the 0.1 mm quantisation.
        const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
        if (u0 < 0 || v0 < 0 || u0 + 1 >= frame.depth.width || v0 + 1 >= frame.depth.height) continue;
        const double d00 = frame.depth.at(u0, v0), d10 = frame.depth.at(u0 + 1, v0);
        const double d01 = frame.depth.at(u0, v0 + 1), d11 = frame.depth.at(u0 + 1, v0 + 1);
        const double low = std::min({d00, d10, d01, d11}), high = std::max({d00, d10, d01, d11});
        if (low == 0 || (high - low) * camera.depth_scale_m > 0.05) continue;
        const double a = u - u0, b = v - v0;
        const double depth_m =
            ((1 - a) * (1 - b) * d00 + a * (1 - b) * d10 + (1 - a) * b * d01 + a * b * d11) * camera.depth_scale_m;
        const Eigen::Vector3d lifted =
            world_from_camera * Eigen::Vector3d((u - camera.intrinsics.cx) / camera.intrinsics.fx * depth_m,
                                                (v - camera.intrinsics.cy) / camera.intrinsics.fy * depth_m, depth_m);
        errors.push_back((lifted - point).norm());
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100);
  // Where the four neighbours straddle two surfaces less than 5 cm apart the interpolation is off (a few
  // points near edges); everywhere else the lifted depth is exact up to the quantisation.
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 3e-4) << "median";
  EXPECT_LT(errors[errors.size() * 95 / 100], 2e-3) << "95th percentile";

  // Masks: the cube (free body) is labelled, the floor is not.
  const RgbdFrame frame = LoadFrame(episode, 0, 0);
  int cube_pixels = 0;
  for (uint16_t value : frame.mask.data) cube_pixels += value == model->FindBody("cube") + 1;
  EXPECT_GT(cube_pixels, 20);
  EXPECT_TRUE(fs::exists(dir / "episode" / "masks.yaml"));
}

TEST(SimEpisode, ResumesAndRefusesOtherStates) {
  const fs::path dir = TempDir();
  auto model = SimModel::Load(kModel, {});
  SimStateSequence states = Demo(model.get());
  SimEpisodeOptions options;
  options.render.width = 64;
  options.render.height = 48;
  options.frames.max_frames = 4;
  const std::string folder = (dir / "episode").string();
  RunSimulateRender(model.get(), states, folder, options, nullptr);
  const std::string first = ReadFileToString(folder + "/front/rgb/000002.png");
  fs::remove(folder + "/front/rgb/000002.png");  // as if interrupted before this frame
  const SimEpisodeSummary again = RunSimulateRender(model.get(), states, folder, options, nullptr);
  EXPECT_EQ(again.frames_rendered, 1);
  EXPECT_EQ(ReadFileToString(folder + "/front/rgb/000002.png"), first);  // deterministic rendering
  states.qpos[0] += 0.01;
  EXPECT_INPUT_ERROR(RunSimulateRender(model.get(), states, folder, options, nullptr), "other states or options");
}

TEST(SimEpisode, SensorModelIsSeededAndOffByDefault) {
  auto model = SimModel::Load(kModel, {});
  SimRenderOptions render;
  render.width = 64;
  render.height = 48;
  SimRenderer renderer(model.get(), render);
  const SimImages clean = renderer.Render(0);
  SimSensorOptions sensor;
  EXPECT_FALSE(sensor.enabled());
  sensor.depth_noise_at_1m_m = 0.002;
  sensor.depth_edge_holes_px = 1;
  sensor.color_noise = 3;
  SimImages a = clean, b = clean, c = clean;
  ApplySensorModel(sensor, 0, 0, &a);
  ApplySensorModel(sensor, 0, 0, &b);
  ApplySensorModel(sensor, 1, 0, &c);
  EXPECT_EQ(a.depth_m, b.depth_m);
  EXPECT_EQ(a.color.rgb, b.color.rgb);
  EXPECT_NE(a.depth_m, c.depth_m);
  int holes = 0;
  double sum_sq = 0;
  int n = 0;
  for (size_t i = 0; i < clean.depth_m.size(); ++i) {
    if (clean.depth_m[i] > 0 && a.depth_m[i] == 0) ++holes;
    if (clean.depth_m[i] > 0 && a.depth_m[i] > 0) {
      const double sigma = 0.002 * clean.depth_m[i] * clean.depth_m[i];
      sum_sq += std::pow((a.depth_m[i] - clean.depth_m[i]) / sigma, 2);
      ++n;
    }
  }
  EXPECT_GT(holes, 10);
  EXPECT_NEAR(std::sqrt(sum_sq / n), 1.0, 0.15);  // noise of the stated size
}

// The names of the fields an options struct visits (its flags and JSON keys), in order.
template <typename Options>
std::vector<std::string> FieldNames(Options options) {
  std::vector<std::string> names;
  options.VisitFields([&](const auto& field) { names.push_back(field.name); });
  return names;
}

// gt_tracks.h5 of the bundled samples stores the JSON of SimTracksOptions: its keys must stay these.
TEST(SimOptions, FlatFieldNamesAreUniqueAndTheStoredKeys) {
  const std::vector<std::string> tracks = FieldNames(SimTracksOptions{});
  const std::set<std::string> stored = {
      "background_share", "cameras", "candidates_per_point", "cube_center_body", "cube_center_m", "cube_side_m",
      "depth_scale_m", "depth_tolerance_m", "depth_tolerance_rel", "first_state", "geom_groups", "height",
      "max_frames", "num_points", "object_share", "robot_prefix", "robot_root_body", "robot_share", "sample_frame",
      "seed", "state_stride", "width"};
  EXPECT_EQ(std::set<std::string>(tracks.begin(), tracks.end()), stored);
  EXPECT_EQ(tracks.size(), stored.size());
  const std::vector<std::string> episode = FieldNames(SimEpisodeOptions{});
  EXPECT_EQ(std::set<std::string>(episode.begin(), episode.end()).size(), episode.size());
}

// Each field out of range is named by the struct that holds it, with its rule.
TEST(SimOptions, ChecksNameTheNestedStruct) {
  SimEpisodeOptions episode;
  episode.render.width = 8;
  EXPECT_INPUT_ERROR(episode.Check(), "SimRenderOptions.width = 8 (must be in [16, 4096])");
  episode = {};
  episode.jpeg_quality = 0;
  EXPECT_INPUT_ERROR(episode.Check(), "SimEpisodeOptions.jpeg_quality = 0 (must be in [1, 100])");
  episode = {};
  episode.sensor.blur_sigma_px = 6;
  EXPECT_INPUT_ERROR(episode.Check(), "SimSensorOptions.blur_sigma_px = 6 (must be in [0, 5] (0 = off))");
  SimTracksOptions tracks;
  tracks.render.geom_groups = {0, kSimGeomGroups};
  EXPECT_INPUT_ERROR(tracks.Check(), "SimRenderOptions.geom_groups = 6 (must be in [0, 5])");
  tracks = {};
  tracks.frames.max_frames = -1;
  EXPECT_INPUT_ERROR(tracks.Check(), "SimFrameOptions.max_frames = -1 (must be >= 0 (0 = all))");
  tracks = {};
  tracks.sampling.cube_side_m = std::numeric_limits<double>::infinity();
  EXPECT_INPUT_ERROR(tracks.Check(), "SimSamplingOptions.cube_side_m = inf (must be finite)");
  tracks = {};
  tracks.sampling.robot_share = tracks.sampling.object_share = tracks.sampling.background_share = 0;
  EXPECT_INPUT_ERROR(tracks.Check(), "SimSamplingOptions.robot_share = 0 (the three shares must not all be 0)");
}

}  // namespace
}  // namespace p4d

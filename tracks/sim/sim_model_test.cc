#include <cmath>
#include <filesystem>

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_render.h"
#include "tracks/sim/sim_tracks.h"

namespace p4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteText;

const std::string kTwoBoxes = "tracks/sim/testdata/two_boxes.xml";

// Two states of the two_boxes model: the cube at rest, then moved by (0.1, -0.05, 0) and turned 90 deg about z.
SimStateSequence TwoStates(const SimModel& model) {
  SimStateSequence states;
  states.nq = model.nq();
  states.nv = model.nv();
  states.time_s = {0.0, 0.1};
  states.qpos = {0, 0, 0.05, 1, 0, 0, 0, 0.1, -0.05, 0.05, std::sqrt(0.5), 0, 0, std::sqrt(0.5)};
  states.qvel.assign(2 * model.nv(), 0.0);
  return states;
}

TEST(SimModel, LoadsMjcfAndNamesItsParts) {
  auto model = SimModel::Load(kTwoBoxes, {});
  EXPECT_EQ(model->nq(), 7);
  EXPECT_EQ(model->nv(), 6);
  EXPECT_EQ(model->num_cameras(), 1);
  EXPECT_EQ(model->camera_name(0), "top");
  EXPECT_GE(model->FindBody("cube"), 1);
  EXPECT_EQ(model->FindBody("nothing"), -1);
}

TEST(SimModel, ReRootsMissingAssetsAndListsTheRootsSearched) {
  const fs::path dir = TempDir();
  // A texture file that the model names by a path of another machine.
  fs::create_directories(dir / "assets" / "textures");
  {
    // A 2x2 PNG written by hand would need zlib; copy a tiny PNG the test suite already has instead.
    const fs::path png = fs::path("samples/synthetic_tabletop/cam0/mask/000000.png");
    ASSERT_TRUE(fs::exists(png));
    fs::copy_file(png, dir / "assets" / "textures" / "wood.png");
  }
  const std::string xml =
      "<mujoco><asset><texture name='t' type='2d' file='/home/someone/robosuite/assets/textures/wood.png'/>"
      "<material name='m' texture='t'/></asset><worldbody><geom type='box' size='1 1 1' material='m'/>"
      "</worldbody></mujoco>";
  WriteText(dir / "model.xml", xml);
  EXPECT_INPUT_ERROR(SimModel::Load((dir / "model.xml").string(), {}), "asset files not found");
  SimModelOptions options;
  options.asset_roots = {(dir / "elsewhere").string()};
  fs::create_directories(dir / "elsewhere");
  EXPECT_INPUT_ERROR(SimModel::Load((dir / "model.xml").string(), options), (dir / "elsewhere").string());
  options.asset_roots = {(dir / "elsewhere").string(), (dir / "assets").string()};
  EXPECT_NO_THROW(SimModel::Load((dir / "model.xml").string(), options));
}

TEST(SimModel, LoadsRobomimicModelFileAndStates) {
  const fs::path dir = TempDir();
  const std::string path = (dir / "demo.hdf5").string();
  {
    H5::H5File file(path, H5F_ACC_TRUNC);
    H5::Group data = file.createGroup("data");
    H5::Group demo = file.createGroup("data/demo_3");
    const std::string xml = ReadFileToString(kTwoBoxes);
    H5::StrType type(H5::PredType::C_S1, xml.size());
    demo.createAttribute("model_file", type, H5::DataSpace(H5S_SCALAR)).write(type, xml.c_str());
    const hsize_t dims[2] = {2, 14};
    const double rows[2][14] = {{0.5, 0, 0, 0.05, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                                {0.6, 0.2, 0, 0.05, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0}};
    demo.createDataSet("states", H5::PredType::IEEE_F64LE, H5::DataSpace(2, dims))
        .write(rows, H5::PredType::NATIVE_DOUBLE);
  }
  SimModelOptions options;
  EXPECT_INPUT_ERROR(SimModel::Load(path, options), "data/demo_0");
  options.demo = 3;
  auto model = SimModel::Load(path, options);
  const SimStateSequence states = ReadSimStates(path, *model, 3);
  ASSERT_EQ(states.size(), 2);
  EXPECT_DOUBLE_EQ(states.time_s[1], 0.6);
  EXPECT_DOUBLE_EQ(states.qpos[7], 0.2);
  EXPECT_DOUBLE_EQ(states.qvel[6], 1.0);
}

TEST(SimModel, StateFilesNameTheRowAndTheExpectedWidths) {
  const fs::path dir = TempDir();
  auto model = SimModel::Load(kTwoBoxes, {});
  WriteText(dir / "qpos.csv", "# qpos only\n0 0 0.05 1 0 0 0\n0.1 0 0.05 1 0 0 0\n");
  const SimStateSequence states = ReadSimStates((dir / "qpos.csv").string(), *model);
  ASSERT_EQ(states.size(), 2);
  EXPECT_DOUBLE_EQ(states.time_s[1], model->timestep_s());
  WriteSimStatesCsv(states, (dir / "full.csv").string());
  const SimStateSequence again = ReadSimStates((dir / "full.csv").string(), *model);
  EXPECT_EQ(again.qpos, states.qpos);
  EXPECT_EQ(again.time_s, states.time_s);
  WriteText(dir / "bad.csv", "0 0 0.05 1 0 0 0\n1 2 3\n");
  EXPECT_INPUT_ERROR(ReadSimStates((dir / "bad.csv").string(), *model), "line 2: expected 14 values");
}

TEST(SimRenderer, DepthIdsAndIntrinsicsMatchTheScene) {
  auto model = SimModel::Load(kTwoBoxes, {});
  SimRenderOptions options;
  options.width = 64;
  options.height = 48;
  SimRenderer renderer(model.get(), options);
  const CameraIntrinsics k = renderer.Intrinsics(0);
  EXPECT_NEAR(k.fy, 24.0 / std::tan(M_PI / 6), 1e-9);
  EXPECT_DOUBLE_EQ(k.fx, k.fy);
  EXPECT_DOUBLE_EQ(k.cx, 31.5);
  const Eigen::Isometry3d world_from_camera = renderer.WorldFromCamera(0);
  EXPECT_TRUE(world_from_camera.linear().col(2).isApprox(Eigen::Vector3d(0, 0, -1)));  // looks down
  EXPECT_TRUE(world_from_camera.linear().col(1).isApprox(Eigen::Vector3d(0, -1, 0)));  // image down = world -y

  const SimImages images = renderer.Render(0);
  const int cube = 1;  // geom order: floor, cube_geom
  // Pixels around the centre see the cube's top (z = 0.1, depth 0.9); a corner sees the floor (depth 1.0).
  EXPECT_EQ(images.geom[24 * 64 + 32], cube);
  EXPECT_NEAR(images.depth_m[24 * 64 + 32], 0.9, 1e-4);
  EXPECT_EQ(images.geom[2 * 64 + 2], 0);
  EXPECT_NEAR(images.depth_m[2 * 64 + 2], 1.0, 1e-4);
  // The cube's edge: x = 0.05 at depth 0.9 projects to u = cx + fx * 0.05 / 0.9.
  const double edge_u = k.cx + k.fx * 0.05 / 0.9;
  EXPECT_EQ(images.geom[24 * 64 + static_cast<int>(std::floor(edge_u - 0.5))], cube);
  EXPECT_EQ(images.geom[24 * 64 + static_cast<int>(std::ceil(edge_u + 0.5))], 0);
}

TEST(SimTracks, PointsLieOnTheSurfacesAndFollowTheirBody) {
  auto model = SimModel::Load(kTwoBoxes, {});
  const SimStateSequence states = TwoStates(*model);
  SimTracksOptions options;
  options.sampling.num_points = 200;
  options.sampling.cube_side_m = 0.6;
  options.sampling.robot_share = 0;
  options.sampling.object_share = 0.5;
  options.sampling.background_share = 0.5;
  options.render.width = 64;
  options.render.height = 48;
  const SimTracksResult result = RunSimulateTracks(model.get(), states, options, nullptr);
  const Tracks& tracks = result.tracks;
  ASSERT_EQ(tracks.num_points, 200);
  ASSERT_EQ(tracks.num_frames, 2);
  EXPECT_EQ(result.summary.points_per_label[static_cast<int>(PointLabel::kObject)], 100);
  EXPECT_EQ(result.summary.points_per_label[static_cast<int>(PointLabel::kBackground)], 100);
  const Eigen::Vector3f shift(0.1f, -0.05f, 0.f);
  int top_visible = 0, bottom_visible = 0, floor_visible = 0;
  for (int i = 0; i < tracks.num_points; ++i) {
    const Eigen::Vector3f p0 = tracks.point(0, i), p1 = tracks.point(1, i);
    if (tracks.label[i] == static_cast<uint8_t>(PointLabel::kObject)) {
      // On the cube's surface, and moved by the rigid motion (turn about the cube's centre, then the shift).
      const Eigen::Vector3f local = p0 - Eigen::Vector3f(0, 0, 0.05f);
      EXPECT_NEAR(local.cwiseAbs().maxCoeff(), 0.05f, 1e-6f);
      const Eigen::Vector3f expected = Eigen::Vector3f(-local.y(), local.x(), local.z()) +
                                       Eigen::Vector3f(0, 0, 0.05f) + shift;
      EXPECT_LT((p1 - expected).norm(), 1e-6f);
      if (local.z() > 0.0499f) top_visible += tracks.is_visible(0, i);
      if (local.z() < -0.0499f) bottom_visible += tracks.is_visible(0, i);
    } else {
      // The floor's top or bottom face (its sides are outside the cube); only the top can be seen.
      EXPECT_TRUE(std::abs(p0.z()) < 1e-6f || std::abs(p0.z() + 0.02f) < 1e-6f) << p0.z();
      EXPECT_EQ(p0, p1);
      if (p0.z() > -0.01f) floor_visible += tracks.is_visible(0, i);
      if (p0.z() < -0.01f) {
        EXPECT_FALSE(tracks.is_visible(0, i));
      }
    }
    EXPECT_TRUE((p0.array().abs() <= 0.3f + 1e-6f).all()) << "outside the sampling cube";
  }
  EXPECT_GT(top_visible, 5);
  EXPECT_EQ(bottom_visible, 0);  // under the cube, facing the floor
  EXPECT_GT(floor_visible, 25);
  ASSERT_EQ(result.rig.cameras.size(), 1u);
  EXPECT_FALSE(result.rig.cameras[0].is_moving());
}

TEST(SimTracks, SamplingIsSpatiallyEvenAndSeeded) {
  auto model = SimModel::Load(kTwoBoxes, {});
  SimSamplingOptions options;
  options.num_points = 100;
  options.cube_side_m = 0.6;
  options.robot_share = 0;
  options.object_share = 0;
  const std::vector<PointLabel> labels = BodyLabels(*model, {});
  const auto a = SampleSurfacePoints(model.get(), labels, options, {});
  const auto b = SampleSurfacePoints(model.get(), labels, options, {});
  ASSERT_EQ(a.size(), 100u);
  const std::vector<float> pa = SurfacePointsInWorld(*model, a), pb = SurfacePointsInWorld(*model, b);
  EXPECT_EQ(pa, pb);
  // 100 points on the floor's 0.6 m x 0.6 m top face (less the cube's 0.1 m footprint): an even spread keeps
  // every pair at least ~0.4 of the grid spacing 0.06 m apart; uniform random sampling would not.
  double min_distance = 1e9;
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t j = i + 1; j < a.size(); ++j) {
      const Eigen::Vector3f d(pa[3 * i] - pa[3 * j], pa[3 * i + 1] - pa[3 * j + 1], pa[3 * i + 2] - pa[3 * j + 2]);
      min_distance = std::min<double>(min_distance, d.norm());
    }
  }
  EXPECT_GT(min_distance, 0.025);
  options.seed = 7;
  EXPECT_NE(SurfacePointsInWorld(*model, SampleSurfacePoints(model.get(), labels, options, {})), pa);
}

TEST(SimTracks, BadOptionsAreInputErrors) {
  auto model = SimModel::Load(kTwoBoxes, {});
  SimTracksOptions options;
  options.sampling.cube_center_body = "no_such_body";
  EXPECT_INPUT_ERROR(RunSimulateTracks(model.get(), TwoStates(*model), options, nullptr), "cube_center_body");
  options = {};
  options.labels.robot_root_body = "arm";
  EXPECT_INPUT_ERROR(RunSimulateTracks(model.get(), TwoStates(*model), options, nullptr), "robot_root_body");
  options = {};
  options.sampling.num_points = 0;
  EXPECT_INPUT_ERROR(RunSimulateTracks(model.get(), TwoStates(*model), options, nullptr),
                     "SimSamplingOptions.num_points = 0");
  options = {};
  options.sampling.cube_center_m = {5, 5, 5};
  options.sampling.cube_side_m = 0.1;
  EXPECT_INPUT_ERROR(RunSimulateTracks(model.get(), TwoStates(*model), options, nullptr), "no drawn surface");
}

}  // namespace
}  // namespace p4d

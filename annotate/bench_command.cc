// p4d bench WHAT: the benchmarks, each against a floor measured in the same run (Google Benchmark times some).
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>

#include <benchmark/benchmark.h>
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <fmt/format.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/stage_flags.h"
#include "core/error.h"
#include "geometry/frame_name.h"
#include "geometry/lift/lift.h"
#include "geometry/synthetic/synthetic_scene.h"
#include "calib/calibrate.h"
#include "calib/detect.h"
#include "calib/target.h"
#include "core/random.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_render.h"
#include "tracks/sim/sim_script.h"
#include "geometry/segment/segment.h"
#include "tracks/tracker/tracker.h"
#include "geometry/episode.h"
#include "geometry/frame_cache.h"
#include "geometry/rosbag/rosbag_import.h"
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <chrono>
#include <algorithm>
#include <cstdlib>

#include "core/atomic_file.h"

namespace p4d::cli {
namespace {

struct BenchArgs {
  std::string what;
  int width = 640;
  int height = 480;
  double min_time_s = 0.2;
  int repetitions = 9;
  std::string json;
  std::string scene;
  int threads = 1;
  int entries = 4;              // batch: episodes of the throughput dataset (copies of --scene)
  int rounds = 3;               // batch: rounds of floor, 1 worker, 2 workers (medians reported)
  int short_frames = 200;       // batch: frames of the short episode of the memory check
  int long_frames = 2000;       // batch: frames of the long one
  int frames = 30;              // import: frames of the bag
};

// Collects the median of each benchmark while the console reporter prints the usual table.
class MedianCollector : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name == "median") {
        // GetAdjustedRealTime is in the run's time unit; we register everything in microseconds.
        medians_ms[run.run_name.function_name] = run.GetAdjustedRealTime() / 1000.0;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> medians_ms;
};

// Runs the registered benchmarks and returns each one's median in milliseconds.
std::map<std::string, double> RunRegistered(const BenchArgs& args) {
  CheckOption(args.min_time_s > 0, "bench", "min_time_s", args.min_time_s, "must be > 0");
  CheckOption(args.repetitions >= 1, "bench", "repetitions", args.repetitions, "must be >= 1");
  const std::string min_time = fmt::format("--benchmark_min_time={}", args.min_time_s);
  const std::string repetitions = fmt::format("--benchmark_repetitions={}", args.repetitions);
  // Repetitions of the floor and of lifting are interleaved in random (seeded by Google Benchmark) order, so that
  // a neighbour's load on this shared machine slows both rather than one of them.
  std::vector<std::string> flags = {"p4d-bench", min_time, repetitions, "--benchmark_report_aggregates_only=true",
                                    "--benchmark_enable_random_interleaving=true"};
  std::vector<char*> argv;
  for (std::string& flag : flags) argv.push_back(flag.data());
  int argc = static_cast<int>(argv.size());
  benchmark::Initialize(&argc, argv.data());
  MedianCollector reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::ClearRegisteredBenchmarks();

  return reporter.medians_ms;
}

void RunBenchLift(const BenchArgs& args) {
  // A realistic frame: the synthetic tabletop (textured table, box, sphere) has depth edges and background.
  SyntheticSceneOptions scene_options;
  scene_options.width = args.width;
  scene_options.height = args.height;
  scene_options.num_frames = 1;
  scene_options.num_track_points = 0;
  scene_options.depth_scale_m = 0.001;  // a typical sensor's millimetres
  const SyntheticScene scene(scene_options);
  const RgbdFrame frame = scene.Render(0, 0);
  const RigCamera& camera = scene.rig().cameras[0];
  const Eigen::Isometry3d world_from_camera = *camera.static_world_from_camera;
  const LiftOptions options;
  const RayTable rays = RayTable::Compute(camera.intrinsics);

  PointCloud cloud;
  LiftCounts counts;
  LiftDepthImage(frame.depth, rays, camera.depth_scale_m, world_from_camera, options, &frame.color, nullptr, &cloud,
                 &counts);
  const size_t lifted = cloud.size();

  benchmark::RegisterBenchmark("floor_read_depth_write_xyz", [&](benchmark::State& state) {
    std::vector<Eigen::Vector3f> points;
    points.reserve(frame.depth.data.size());
    const float scale = static_cast<float>(camera.depth_scale_m);
    for (auto _ : state) {
      points.clear();
      // The floor: one pass reading every depth value and writing as many float xyz points as lifting produces.
      for (uint16_t d : frame.depth.data) {
        if (d != 0 && points.size() < lifted) points.emplace_back(d * scale, d * scale, d * scale);
      }
      benchmark::DoNotOptimize(points.data());
      benchmark::ClobberMemory();
    }
  })->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("lift_depth_image", [&](benchmark::State& state) {
    PointCloud out;
    out.points_in_world.reserve(frame.depth.data.size());
    out.colors.reserve(frame.depth.data.size());
    for (auto _ : state) {
      out.points_in_world.clear();
      out.colors.clear();
      LiftDepthImage(frame.depth, rays, camera.depth_scale_m, world_from_camera, options, &frame.color, nullptr, &out,
                     nullptr);
      benchmark::DoNotOptimize(out.points_in_world.data());
      benchmark::ClobberMemory();
    }
  })->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("ray_table_once_per_camera", [&](benchmark::State& state) {
    for (auto _ : state) benchmark::DoNotOptimize(RayTable::Compute(camera.intrinsics).xy.data());
  })->Unit(benchmark::kMicrosecond);

  const std::map<std::string, double> medians_ms = RunRegistered(args);
  const double floor_ms = medians_ms.at("floor_read_depth_write_xyz");
  const double lift_ms = medians_ms.at("lift_depth_image");
  const double rays_ms = medians_ms.at("ray_table_once_per_camera");
  const double ratio = lift_ms / floor_ms;
  fmt::print("\nlift {}x{}: {} of {} pixels lifted ({} flying, {} no depth)\n", args.width, args.height, lifted,
             counts.pixels, counts.flying, counts.no_depth);
  fmt::print("| lift one {}x{} frame | {:.3f} ms | floor {:.3f} ms | ratio {:.2f} (goal <= 3) | ray table {:.1f} ms once |\n",
             args.width, args.height, lift_ms, floor_ms, ratio, rays_ms);
  if (!args.json.empty()) {
    WriteSummary({{"benchmark", "lift"}, {"width", args.width}, {"height", args.height}, {"points", lifted},
                  {"lift_ms", lift_ms}, {"floor_ms", floor_ms}, {"ratio", ratio}, {"ray_table_ms", rays_ms},
                  {"goal_ratio", 3.0}},
                 args.json);
  }
}


// p4d bench calib: AprilTag detection on rendered 1280x720 frames of the board scene against libapriltag alone,
// and the rig solve for 3 cameras x 100 views against OpenCV's calibrateCamera on the same observations.
void RunBenchCalib(const BenchArgs& args) {
  const std::string scene = args.scene.empty() ? std::string("samples/scenes/apriltag_board.xml") : args.scene;
  std::unique_ptr<SimModel> model = SimModel::Load(scene, {});
  const SimMotionScript script = ReadMotionScript(
      (std::filesystem::path(scene).parent_path() / "apriltag_board_motion.yaml").string());
  const SimStateSequence states = RunMotionScript(model.get(), script);
  const CalibrationTarget target =
      ReadTarget((std::filesystem::path(scene).parent_path() / "apriltag_board.yaml").string());
  SimRenderOptions render;
  render.width = 1280;
  render.height = 720;
  SimRenderer renderer(model.get(), render);
  const int camera = model->FindCamera("cam_centre");
  std::vector<GreyImage> frames;
  for (int f = 0; f < states.size(); f += std::max(1, states.size() / 8)) {
    model->SetState(states, f);
    const SimImages images = renderer.Render(camera);
    GreyImage grey;
    grey.width = images.width;
    grey.height = images.height;
    grey.data = ToGrey(images.color);
    frames.push_back(std::move(grey));
  }
  DetectionOptions detection;
  AprilTagDetector detector(target.family, detection, target.tag_border_bits());
  int64_t points = 0;
  for (const GreyImage& frame : frames) points += DetectTarget(target, frame, detection, &detector).point_ids.size();

  // 3 cameras x 100 views: the rendered rig's cameras, board poses spread in front of them (seeded), exact
  // projections with 0.2 px noise; points outside an image are not observed.
  const Rig truth = [&] {
    Rig rig;
    model->SetState(states, 0);  // the cameras are fixed: any state gives their poses
    for (int c = 0; c < model->num_cameras(); ++c) {
      RigCamera rig_camera;
      rig_camera.name = model->camera_name(c);
      rig_camera.intrinsics = renderer.Intrinsics(c);
      rig_camera.static_world_from_camera = renderer.WorldFromCamera(c);
      rig.cameras.push_back(rig_camera);
    }
    return rig;
  }();
  CalibrationInput input;
  input.target = target;
  Random random{1};
  const std::vector<Eigen::Vector3d> board_points = target.Points();
  for (const RigCamera& rig_camera : truth.cameras) {
    CalibrationCameraInput camera_input;
    camera_input.name = rig_camera.name;
    camera_input.width = rig_camera.intrinsics.width;
    camera_input.height = rig_camera.intrinsics.height;
    input.cameras.push_back(camera_input);
  }
  for (int v = 0; v < 100; ++v) {
    // The board centre near (0.15, 0, 0.4), facing +x, turned and tilted by up to ~30 degrees.
    const Eigen::Vector3d angles(0.5 * (2 * random.Uniform() - 1), 0.5 * (2 * random.Uniform() - 1),
                                 0.5 * (2 * random.Uniform() - 1));
    Eigen::Isometry3d world_from_board = Eigen::Isometry3d::Identity();
    world_from_board.linear() = (Eigen::AngleAxisd(angles.z(), Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(angles.y(), Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(angles.x(), Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix() *
                                (Eigen::Matrix3d() << 0, 0, -1, 1, 0, 0, 0, -1, 0).finished();
    world_from_board.translation() = Eigen::Vector3d(0.15 + 0.1 * random.Uniform(), 0.2 * random.Uniform() - 0.1,
                                                     0.4 + 0.2 * random.Uniform() - 0.1) -
                                     world_from_board.linear() * Eigen::Vector3d(0.124, 0.098, 0);
    for (size_t c = 0; c < truth.cameras.size(); ++c) {
      const RigCamera& rig_camera = truth.cameras[c];
      const Eigen::Isometry3d camera_from_board = rig_camera.static_world_from_camera->inverse() * world_from_board;
      CalibrationView view;
      view.frame = v;
      for (size_t i = 0; i < board_points.size(); ++i) {
        const Eigen::Vector3d p = camera_from_board * board_points[i];
        if (p.z() <= 0) continue;
        const Eigen::Vector2d pixel =
            rig_camera.intrinsics.Project(p) + 0.2 * Eigen::Vector2d(random.Normal(), random.Normal());
        if (pixel.x() < 0 || pixel.y() < 0 || pixel.x() > rig_camera.intrinsics.width - 1 ||
            pixel.y() > rig_camera.intrinsics.height - 1) {
          continue;
        }
        view.observation.point_ids.push_back(static_cast<int>(i));
        view.observation.pixels.push_back(pixel);
      }
      input.cameras[c].views.push_back(view);
    }
  }
  CalibrationOptions options;
  options.min_view_angle_deg = 0;
  const CalibrationResult check = RunCalibration(input, options, nullptr);

  int index = 0;
  benchmark::RegisterBenchmark("libapriltag_detect_1280x720", [&](benchmark::State& state) {
    for (auto _ : state) {
      const GreyImage& frame = frames[index++ % frames.size()];
      benchmark::DoNotOptimize(detector.Detect(frame.data.data(), frame.width, frame.height).size());
    }
  })->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("detect_target_1280x720", [&](benchmark::State& state) {
    for (auto _ : state) {
      const GreyImage& frame = frames[index++ % frames.size()];
      benchmark::DoNotOptimize(DetectTarget(target, frame, detection, &detector).point_ids.size());
    }
  })->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("opencv_calibrate_camera_3x100", [&](benchmark::State& state) {
    for (auto _ : state) benchmark::DoNotOptimize(CalibrateEachCameraWithOpenCv(input).size());
  })->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("rig_solve_3x100", [&](benchmark::State& state) {
    for (auto _ : state) benchmark::DoNotOptimize(RunCalibration(input, options, nullptr).rms_px);
  })->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("rig_solve_3x100_no_covariance", [&](benchmark::State& state) {
    CalibrationOptions fast = options;
    fast.compute_covariance = false;
    for (auto _ : state) benchmark::DoNotOptimize(RunCalibration(input, fast, nullptr).rms_px);
  })->Unit(benchmark::kMicrosecond);
  BenchArgs quick = args;
  const std::map<std::string, double> ms = RunRegistered(quick);
  const double raw = ms.at("libapriltag_detect_1280x720"), ours = ms.at("detect_target_1280x720");
  const double opencv = ms.at("opencv_calibrate_camera_3x100"), solve = ms.at("rig_solve_3x100");
  const double solve_fast = ms.at("rig_solve_3x100_no_covariance");
  fmt::print("\ndetection: {} frames 1280x720, {:.0f} target points per frame\n", frames.size(),
             static_cast<double>(points) / frames.size());
  fmt::print("| detect 1280x720 | {:.1f} ms | libapriltag alone {:.1f} ms | ratio {:.2f} |\n", ours, raw, ours / raw);
  fmt::print("| rig solve 3 cameras x 100 views | {:.0f} ms ({:.0f} ms without covariance) | OpenCV calibrateCamera x3 "
             "{:.0f} ms | ratio {:.2f} ({:.2f}) | RMS {:.3f} px |\n",
             solve, solve_fast, opencv, solve / opencv, solve_fast / opencv, check.rms_px);
  if (!args.json.empty()) {
    WriteSummary({{"benchmark", "calib"}, {"detect_ms", ours}, {"libapriltag_ms", raw}, {"detect_ratio", ours / raw},
                  {"solve_ms", solve}, {"solve_no_covariance_ms", solve_fast}, {"opencv_calibrate_camera_ms", opencv},
                  {"solve_ratio", solve / opencv}, {"rms_px", check.rms_px}},
                 args.json);
  }
}
// The median of `values` (the upper of the middle two for an even count); 0 for none.
double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

// The decode-only floor: seconds to read every frame of `episode` (colour, depth, masks) `copies` times, one thread.
double DecodeSeconds(const Episode& episode, int copies) {
  const auto t0 = std::chrono::steady_clock::now();
  int64_t bytes = 0;
  for (int e = 0; e < copies; ++e) {
    for (int c = 0; c < episode.num_cameras(); ++c) {
      for (int t = 0; t < episode.num_frames(); ++t) bytes += LoadFrame(episode, c, t).depth.data.size();
    }
  }
  benchmark::DoNotOptimize(bytes);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// p4d bench track: the tracker on an episode (default the 640x480 board sample, 3 cameras x 61 PNG frames) with
// 1024 sampled points against a decode-only pass over the same frames (colour, depth, masks) in the same run, one
// thread (OpenCV's too). Median of the repetitions.
void RunBenchTrack(const BenchArgs& args) {
  cv::setNumThreads(1);
  const std::string path = args.scene.empty() ? "samples/apriltag_board" : args.scene;
  const Episode episode = OpenEpisode(path);
  TrackerOptions options;
  using Clock = std::chrono::steady_clock;
  std::vector<double> decode_s, track_s;
  for (int r = 0; r < args.repetitions; ++r) {
    decode_s.push_back(DecodeSeconds(episode, 1));
    auto t1 = Clock::now();
    const TrackerResult result = RunTrack({episode}, options, nullptr);
    benchmark::DoNotOptimize(result.tracks.points.data());
    track_s.push_back(std::chrono::duration<double>(Clock::now() - t1).count());
  }
  const double decode = Median(decode_s), track = Median(track_s);
  const int views = episode.num_cameras() * episode.num_frames();
  const RigCamera& camera = episode.rig.cameras[0];
  fmt::print("tracking {} ({} cameras x {} frames, {}x{}), {} points, 1 thread, median of {}:\n", path,
             episode.num_cameras(), episode.num_frames(), camera.intrinsics.width, camera.intrinsics.height,
             options.num_points, args.repetitions);
  fmt::print("| track | {:.2f} s | {:.1f} camera-frames/s | decode-only floor {:.2f} s | ratio {:.2f} |\n", track,
             views / track, decode, track / decode);
  if (!args.json.empty()) {
    WriteSummary({{"benchmark", "track"}, {"episode", path}, {"track_s", track}, {"decode_s", decode},
                  {"camera_frames_per_s", views / track}, {"ratio", track / decode}},
                 args.json);
  }
}

// CPU seconds (user + system) of this process's threads so far.
double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + t.tv_nsec * 1e-9;
}

// p4d bench segment: segmentation as `p4d segment` and `p4d annotate` run it (a frame cache of their default size,
// new each repetition: each depth image decoded once, ahead of the passes on a thread of its own) on an episode
// (default the 640x480 board sample, fixed cameras; a TUM folder for a moving camera), against tracking as
// `p4d track` runs it; each in CPU time (every thread of the process) and wall time, OpenCV on one thread, median of
// the repetitions. The goal: segmentation at most the tracking cost per camera-frame (fixed cameras) and 50 ms per
// frame (moving).
void RunBenchSegment(const BenchArgs& args) {
  cv::setNumThreads(1);
  const std::string path = args.scene.empty() ? "samples/apriltag_board" : args.scene;
  const Episode episode = OpenEpisode(path);
  using Clock = std::chrono::steady_clock;
  std::vector<double> segment_s, track_s, segment_cpu_s, track_cpu_s;
  const std::filesystem::path out = std::filesystem::temp_directory_path() /
                                    ("p4d_bench_segment_" + std::to_string(static_cast<long long>(getpid())));
  for (int r = 0; r < args.repetitions; ++r) {
    std::filesystem::remove_all(out);
    Episode cached = episode;
    cached.frame_cache = std::make_shared<FrameCache>(kDefaultFrameCacheMb << 20);
    const double cpu0 = ProcessCpuSeconds();
    auto t0 = Clock::now();
    const SegmentSummary summary = RunSegment(cached, SegmentOptions{}, nullptr, out.string(), nullptr);
    benchmark::DoNotOptimize(summary.frames);
    auto t1 = Clock::now();
    const double cpu1 = ProcessCpuSeconds();
    const TrackerResult result = RunTrack({episode}, TrackerOptions{}, nullptr);
    benchmark::DoNotOptimize(result.tracks.points.data());
    auto t2 = Clock::now();
    segment_s.push_back(std::chrono::duration<double>(t1 - t0).count());
    track_s.push_back(std::chrono::duration<double>(t2 - t1).count());
    segment_cpu_s.push_back(cpu1 - cpu0);
    track_cpu_s.push_back(ProcessCpuSeconds() - cpu1);
  }
  std::filesystem::remove_all(out);
  const double segment = Median(segment_s), track = Median(track_s);
  const double segment_cpu = Median(segment_cpu_s), track_cpu = Median(track_cpu_s);
  const int views = episode.num_cameras() * episode.num_frames();
  const RigCamera& camera = episode.rig.cameras[0];
  fmt::print("segmenting {} ({} cameras x {} frames, {}x{}), OpenCV on 1 thread, median of {}:\n", path,
             episode.num_cameras(), episode.num_frames(), camera.intrinsics.width, camera.intrinsics.height,
             args.repetitions);
  fmt::print("| segment | {:.1f} ms CPU per camera-frame ({:.1f} wall) | track (1024 points) {:.1f} ms CPU ({:.1f} "
             "wall) | ratio {:.2f} (wall {:.2f}) |\n",
             1000 * segment_cpu / views, 1000 * segment / views, 1000 * track_cpu / views, 1000 * track / views,
             segment_cpu / track_cpu, segment / track);
  if (!args.json.empty()) {
    WriteSummary({{"benchmark", "segment"}, {"episode", path}, {"segment_s", segment}, {"track_s", track},
                  {"segment_cpu_s", segment_cpu}, {"track_cpu_s", track_cpu},
                  {"segment_ms_per_camera_frame", 1000 * segment_cpu / views},
                  {"track_ms_per_camera_frame", 1000 * track_cpu / views}, {"ratio", segment_cpu / track_cpu},
                  {"wall_ratio", segment / track}},
                 args.json);
  }
}

// A dataset for p4d bench batch under `root`: `copies` links to `episode` (data/e0, e1, ...).
std::string LinkedDataset(const std::filesystem::path& root, const std::string& episode, int copies) {
  namespace fs = std::filesystem;
  const fs::path data = root / "data";
  fs::create_directories(data);
  for (int i = 0; i < copies; ++i) fs::create_directory_symlink(fs::absolute(episode), data / fmt::format("e{}", i));
  return data.string();
}

// An episode of `frames` frames made of `episode`'s frames over and over (P4D layout, files linked): the memory
// check's long and short episodes, with the same content per frame.
void CyclicEpisode(const Episode& episode, int frames, const std::filesystem::path& out) {
  namespace fs = std::filesystem;
  fs::create_directories(out);
  fs::copy_file(fs::path(episode.path) / "rig.yaml", out / "rig.yaml");
  if (fs::exists(fs::path(episode.path) / "masks.yaml")) fs::copy_file(fs::path(episode.path) / "masks.yaml", out / "masks.yaml");
  for (int c = 0; c < episode.num_cameras(); ++c) {
    for (int t = 0; t < frames; ++t) {
      const FrameFiles& files = episode.files[c][t % episode.num_frames()];
      for (const auto& [kind, source] : {std::pair<const char*, std::string>{"rgb", files.rgb}, {"depth", files.depth},
                                         {"mask", files.mask}}) {
        if (source.empty()) continue;
        const fs::path folder = out / episode.rig.cameras[c].name / kind;
        fs::create_directories(folder);
        fs::create_symlink(fs::absolute(source), folder / FrameFileName(t, fs::path(source).extension().string()));
      }
    }
  }
}

// CPU seconds (user + system) of this process's waited-for children so far.
double ChildrenCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + t.tv_usec * 1e-6; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// Runs `p4d batch DATA -o OUT --jobs J` as a child process; returns its wall time, seconds, and its CPU time (the
// batch and its workers) in *cpu_s when given.
double TimedBatch(const std::string& data, const std::string& out, int jobs, const std::string& options,
                  double* cpu_s = nullptr) {
  const double cpu0 = ChildrenCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  // The shell's own /proc/self/exe is the shell: this program's path is resolved here.
  const std::string command = fmt::format("'{}' batch '{}' -o '{}' --jobs {} --annotate-options '{}' >/dev/null 2>&1",
                                          ProgramPath(), data, out, jobs,
                                          options);
  if (std::system(command.c_str()) != 0) throw InputError(data, "batch", "every entry done", "a failure (" + command + ")");
  if (cpu_s != nullptr) *cpu_s = ChildrenCpuSeconds() - cpu0;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double PeakMemoryMb(const std::string& out) {
  const nlohmann::json index = nlohmann::json::parse(ReadFileToString(out + "/index.json"));
  return index["entries"][0].value("peak_memory_mb", 0.0);
}

// One round of p4d bench batch: the floor, then the dataset with 1 and with 2 workers (wall and CPU seconds).
struct BatchRound {
  double decode_s = 0, one_s = 0, one_cpu_s = 0, two_s = 0, two_cpu_s = 0;
};

// p4d bench batch: the dataset throughput end to end (segment, track, write tracks, PLY, overlay videos) of --entries
// copies of an episode (default the 640x480 board sample, 3 cameras x 61 frames) with 1 and with 2 worker processes,
// against a decode-only floor (every frame read once, one thread), in --rounds rounds of floor, 1 worker, 2 workers
// (this machine's speed drifts within minutes: each round's ratios are taken within the round, the medians
// reported); the peak memory of one worker on a 200- and a 2000-frame episode (the synthetic sample's frames over
// and over); wall-time projections for LIBERO- and DROID-size datasets on 32 and 100 cores from the per-core rate
// and the 2-worker scaling.
void RunBenchBatch(const BenchArgs& args) {
  namespace fs = std::filesystem;
  if (args.rounds < 1) throw InputError("bench", "--rounds", "at least 1", std::to_string(args.rounds));
  const std::string path = args.scene.empty() ? "samples/apriltag_board" : args.scene;
  const Episode episode = OpenEpisode(path);
  const fs::path root = fs::temp_directory_path() / fmt::format("p4d_bench_batch_{}", static_cast<long long>(getpid()));
  fs::remove_all(root);
  const std::string data = LinkedDataset(root, path, args.entries);
  const std::string options = (root / "annotate.ini").string();
  WriteFileAtomically(options, "[annotate]\nmasks = segment\noverlay-num-stills = 0\n");
  std::vector<BatchRound> rounds(args.rounds);
  std::vector<double> ratio, cpu_ratio, scaling_of;
  for (BatchRound& r : rounds) {
    r.decode_s = DecodeSeconds(episode, args.entries);
    r.one_s = TimedBatch(data, (root / "out1").string(), 1, options, &r.one_cpu_s);
    r.two_s = TimedBatch(data, (root / "out2").string(), 2, options, &r.two_cpu_s);
    fs::remove_all(root / "out1");
    fs::remove_all(root / "out2");
    ratio.push_back(r.one_s / r.decode_s);
    cpu_ratio.push_back(r.one_cpu_s / r.decode_s);
    scaling_of.push_back(r.one_s / r.two_s);
  }
  auto median_of = [&](double BatchRound::*field) {
    std::vector<double> values;
    for (const BatchRound& r : rounds) values.push_back(r.*field);
    return Median(values);
  };
  const double decode_s = median_of(&BatchRound::decode_s), one_s = median_of(&BatchRound::one_s);
  const double one_cpu_s = median_of(&BatchRound::one_cpu_s), two_s = median_of(&BatchRound::two_s);
  const double two_cpu_s = median_of(&BatchRound::two_cpu_s);
  const double camera_frames = static_cast<double>(args.entries) * episode.num_cameras() * episode.num_frames();
  const double per_core = camera_frames / one_s, scaling = Median(scaling_of);
  // Memory: one worker on a short and a long episode of the same frames.
  const Episode synthetic = OpenEpisode("samples/synthetic_tabletop");
  std::vector<double> peak_mb;
  for (int frames : {args.short_frames, args.long_frames}) {
    const fs::path folder = root / fmt::format("memory_{}", frames);
    CyclicEpisode(synthetic, frames, folder / "data" / "episode");
    TimedBatch((folder / "data").string(), (folder / "out").string(), 1, options);
    peak_mb.push_back(PeakMemoryMb((folder / "out").string()));
  }
  fs::remove_all(root);
  // Projections: the per-core rate times the cores, at the 2-worker scaling efficiency (scaling / 2) per core.
  const double efficiency = scaling / 2;
  constexpr double libero = 270e3 * 2;  // camera-frames of LIBERO: 4 suites x 10 tasks x 50 demos, ~270k frames x 2
  constexpr double droid = 57e6;         // camera-frames of DROID, as the issue sizes it
  auto hours = [&](double frames, int cores) { return frames / (per_core * cores * efficiency) / 3600; };
  auto list = [](const std::vector<double>& values) { return fmt::format("{:.2f}", fmt::join(values, ", ")); };
  const RigCamera& camera = episode.rig.cameras[0];
  fmt::print("p4d batch over {} copies of {} ({} cameras x {} frames, {}x{}), segment + track + write, {} rounds of "
             "floor, 1 worker, 2 workers (medians):\n",
             args.entries, path, episode.num_cameras(), episode.num_frames(), camera.intrinsics.width,
             camera.intrinsics.height, args.rounds);
  fmt::print("| 1 worker | {:.1f} s | {:.2f} camera-frames/s per core | decode-only floor {:.1f} s | ratio {:.2f} "
             "(rounds {}) |\n",
             one_s, per_core, decode_s, Median(ratio), list(ratio));
  // CPU time too: one worker also uses part of the second core (its read-ahead and video encoders' threads,
  // OpenCV's pool), which the wall-time ratio does not show: with a worker per core, the CPU ratio is the one.
  fmt::print("| 1 worker CPU | {:.1f} s | {:.2f} cores busy | ratio of CPU to the floor {:.2f} (rounds {}) |\n",
             one_cpu_s, one_cpu_s / one_s, Median(cpu_ratio), list(cpu_ratio));
  fmt::print("| 2 workers | {:.1f} s | scaling {:.2f}x (goal >= 1.8; rounds {}) | CPU {:.1f} s, {:.2f} cores busy |\n",
             two_s, scaling, list(scaling_of), two_cpu_s, two_cpu_s / two_s);
  // The growth too: the ratio also moves with what every worker holds whatever the length (the program's pages).
  fmt::print("| peak memory per worker | {} frames {:.0f} MB | {} frames {:.0f} MB | ratio {:.2f} (goal <= 1.2) | "
             "growth {:.0f} MB |\n",
             args.short_frames, peak_mb[0], args.long_frames, peak_mb[1], peak_mb[1] / peak_mb[0],
             peak_mb[1] - peak_mb[0]);
  fmt::print("| projected wall time | LIBERO ({:.0f}k camera-frames) {:.1f} h on 32 cores, {:.1f} h on 100 | DROID "
             "({:.0f}M) {:.0f} h on 32, {:.0f} h on 100 |\n",
             libero / 1e3, hours(libero, 32), hours(libero, 100), droid / 1e6, hours(droid, 32), hours(droid, 100));
  if (!args.json.empty()) {
    nlohmann::json round_json = nlohmann::json::array();
    for (const BatchRound& r : rounds) {
      round_json.push_back({{"decode_s", r.decode_s}, {"one_worker_s", r.one_s}, {"one_worker_cpu_s", r.one_cpu_s},
                            {"two_workers_s", r.two_s}, {"two_workers_cpu_s", r.two_cpu_s}});
    }
    WriteSummary({{"benchmark", "batch"}, {"episode", path}, {"entries", args.entries}, {"rounds", round_json},
                  {"one_worker_s", one_s}, {"two_workers_s", two_s}, {"decode_s", decode_s},
                  {"ratio", Median(ratio)}, {"cpu_ratio", Median(cpu_ratio)},
                  {"one_worker_cpu_s", one_cpu_s}, {"two_workers_cpu_s", two_cpu_s},
                  {"camera_frames_per_s_per_core", per_core},
                  {"scaling", scaling}, {"peak_memory_mb", peak_mb}, {"memory_ratio", peak_mb[1] / peak_mb[0]},
                  {"memory_growth_mb", peak_mb[1] - peak_mb[0]},
                  {"libero_hours_32_cores", hours(libero, 32)}, {"libero_hours_100_cores", hours(libero, 100)},
                  {"droid_hours_32_cores", hours(droid, 32)}, {"droid_hours_100_cores", hours(droid, 100)}},
                 args.json);
  }
}

// The real Kinect frames of p4d bench import, and the bundled stand-in when ../shared/data is absent.
constexpr const char* kImportScene = "../shared/data/tum_fr3_teddy_part";
constexpr const char* kImportFallbackScene = "samples/apriltag_board";

// Bytes of the files under `folder`, recursively.
int64_t FolderBytes(const std::filesystem::path& folder) {
  int64_t bytes = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder)) {
    if (entry.is_regular_file()) bytes += static_cast<int64_t>(entry.file_size());
  }
  return bytes;
}

// Whether the colour and depth images of two imports of one bag decode to the same pixels.
bool SamePixels(const std::string& a, const std::string& b) {
  const Episode first = OpenEpisode(a), second = OpenEpisode(b);
  if (first.num_frames() != second.num_frames()) return false;
  for (int t = 0; t < first.num_frames(); ++t) {
    const RgbdFrame x = LoadFrame(first, 0, t), y = LoadFrame(second, 0, t);
    if (x.color.rgb != y.color.rgb || x.depth.data != y.depth.data) return false;
  }
  return true;
}

// p4d bench import: `p4d import rosbag` of a bag of --frames real Kinect frames (640x480, raw rgb8 + 32FC1 metres,
// written from ../shared/data/tum_fr3_teddy_part; else from the bundled board sample's first camera, and it says so)
// at the default PNG level and at level 9 (every import before issue 25), against the floor: encoding the same frames
// (the imported colour and 16-bit depth) as PNG at OpenCV's level 1, in memory. One thread, median of the
// repetitions, the three interleaved.
void RunBenchImport(const BenchArgs& args) {
  namespace fs = std::filesystem;
  using Clock = std::chrono::steady_clock;
  CheckOption(args.repetitions >= 1, "bench", "repetitions", args.repetitions, "must be >= 1");
  CheckOption(args.frames >= 1, "bench", "frames", args.frames, "must be >= 1");
  cv::setNumThreads(1);
  const bool real = args.scene.empty() && fs::exists(kImportScene);
  const std::string path = !args.scene.empty() ? args.scene : real ? kImportScene : kImportFallbackScene;
  if (args.scene.empty() && !real) {
    Log("bench", fmt::format("{} is absent: the bag is made of {} instead (rendered, not real, frames)", kImportScene,
                             kImportFallbackScene));
  }
  const Episode episode = OpenEpisode(path);
  const int frames = std::min(args.frames, episode.num_frames());
  const fs::path root =
      fs::temp_directory_path() / fmt::format("p4d_bench_import_{}", static_cast<long long>(getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  const std::string bag = (root / "kinect.bag").string(), mcap = (root / "kinect.mcap").string();
  WriteRawRgbdBag(episode, 0, frames, bag);
  WriteRawRgbdMcap(episode, 0, frames, mcap, "");  // the same frames as ROS 2 records them (uncompressed chunks)
  RosbagImportOptions fast, smallest;
  smallest.png.png_compression = kPngCompressionSmallest;
  const auto import = [&](const RosbagImportOptions& options, const std::string& out,
                          const std::string& recording = "") {
    RosbagImportInput input;
    input.bags = {recording.empty() ? bag : recording};
    input.output = out;
    const auto t0 = Clock::now();
    const RosbagImportSummary summary = RunRosbagImport(input, options, nullptr);
    benchmark::DoNotOptimize(summary.frames);
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };
  // The floor's frames: what the import writes, decoded (BGR colour as OpenCV encodes it, 16-bit depth).
  const std::string fast_out = (root / "fast").string(), smallest_out = (root / "smallest").string();
  const std::string mcap_out = (root / "mcap").string();
  import(fast, fast_out);
  import(smallest, smallest_out);
  import(fast, mcap_out, mcap);
  const bool same_pixels = SamePixels(fast_out, smallest_out), same_as_ros1 = SamePixels(fast_out, mcap_out);
  const int64_t fast_bytes = FolderBytes(fast_out), smallest_bytes = FolderBytes(smallest_out);
  std::vector<cv::Mat> images;
  {
    const Episode imported = OpenEpisode(fast_out);
    for (int t = 0; t < frames; ++t) {
      RgbdFrame frame = LoadFrame(imported, 0, t);
      cv::Mat bgr;
      cv::cvtColor(cv::Mat(frame.color.height, frame.color.width, CV_8UC3, frame.color.rgb.data()), bgr,
                   cv::COLOR_RGB2BGR);
      images.push_back(bgr);
      images.push_back(cv::Mat(frame.depth.height, frame.depth.width, CV_16UC1, frame.depth.data.data()).clone());
    }
  }
  std::vector<double> floor_s, fast_s, smallest_s, mcap_s;
  for (int r = 0; r < args.repetitions; ++r) {
    const auto t0 = Clock::now();
    size_t encoded = 0;
    for (const cv::Mat& image : images) {
      std::vector<uchar> png;
      cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, kPngCompressionFast});
      encoded += png.size();
    }
    benchmark::DoNotOptimize(encoded);
    floor_s.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    fs::remove_all(fast_out);
    fs::remove_all(smallest_out);
    fs::remove_all(mcap_out);
    fast_s.push_back(import(fast, fast_out));
    smallest_s.push_back(import(smallest, smallest_out));
    mcap_s.push_back(import(fast, mcap_out, mcap));
  }
  fs::remove_all(root);
  const double floor = Median(floor_s), after = Median(fast_s), before = Median(smallest_s);
  const double ros2 = Median(mcap_s);
  const auto ms = [&](double seconds) { return 1000 * seconds / frames; };
  const auto mb = [](int64_t bytes) { return bytes / 1e6; };
  const RigCamera& camera = episode.rig.cameras[0];
  fmt::print("p4d import rosbag of {} frames of {} ({}x{}, raw rgb8 + 32FC1{}), 1 thread, median of {}:\n", frames,
             path, camera.intrinsics.width, camera.intrinsics.height, real ? ", real Kinect frames" : "",
             args.repetitions);
  fmt::print("| floor: PNG level 1 encode of the same frames | {:.1f} ms per frame |\n", ms(floor));
  fmt::print("| import, --png-compression {} (default) | {:.1f} ms per frame | ratio {:.2f} (goal <= 3) | "
             "{:.1f} MB |\n",
             kPngCompressionDefault, ms(after), after / floor, mb(fast_bytes));
  fmt::print("| import, --png-compression 9 (before) | {:.1f} ms per frame | ratio {:.2f} | {:.1f} MB |\n",
             ms(before), before / floor, mb(smallest_bytes));
  fmt::print("| decoded pixels of the two imports | {} |\n", same_pixels ? "identical" : "DIFFERENT");
  constexpr double kRos2GoalRatio = 1.2;  // issue 29: reading is not the bottleneck
  fmt::print("| import of the same frames from a ROS 2 MCAP file (default level) | {:.1f} ms per frame | ratio to the "
             "ROS 1 bag {:.2f} (goal <= {}) | pixels {} |\n",
             ms(ros2), ros2 / after, kRos2GoalRatio, same_as_ros1 ? "identical" : "DIFFERENT");
  if (!args.json.empty()) {
    WriteSummary({{"benchmark", "import"}, {"episode", path}, {"real_frames", real}, {"frames", frames},
                  {"floor_ms_per_frame", ms(floor)}, {"default_png_compression", kPngCompressionDefault},
                  {"import_ms_per_frame", ms(after)}, {"ratio", after / floor},
                  {"import_level9_ms_per_frame", ms(before)}, {"ratio_level9", before / floor},
                  {"bytes", fast_bytes}, {"bytes_level9", smallest_bytes}, {"same_pixels", same_pixels},
                  {"mcap_import_ms_per_frame", ms(ros2)}, {"mcap_to_ros1_ratio", ros2 / after},
                  {"mcap_same_pixels", same_as_ros1}, {"mcap_goal_ratio", kRos2GoalRatio},
                  {"goal_ratio", 3.0}},
                 args.json);
  }
}

// One start of `program --version` (stdout to /dev/null): its wall time in seconds. (Not its memory: a spawned
// child's ru_maxrss counts the parent's pages it shared before exec.) Throws InternalError when it cannot be
// started or fails.
double TimeStart(const std::string& program) {
  const char* argv[] = {program.c_str(), "--version", nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, program.c_str(), &actions, nullptr, const_cast<char**>(argv), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) throw InternalError(program + ": cannot start it: " + std::strerror(spawned));
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw InternalError(program + " --version failed");
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// p4d bench startup: the start of p4d (every command but the torch ones) and of p4d-train (the torch commands; the
// whole program before they were split off) against the floor of starting a program that does nothing (/bin/true),
// interleaved, median of the repetitions (x 10: a start is short).
void RunBenchStartup(const BenchArgs& args) {
  CheckOption(args.repetitions >= 1, "bench", "repetitions", args.repetitions, "must be >= 1");
  const std::filesystem::path folder = std::filesystem::path(ProgramPath()).parent_path();
  const std::vector<std::string> programs = {"/bin/true", (folder / "p4d").string(), (folder / kTorchProgram).string()};
  constexpr int kStartsPerRepetition = 10;
  const int starts = args.repetitions * kStartsPerRepetition;
  std::vector<std::vector<double>> seconds(programs.size());
  for (int r = 0; r < starts; ++r) {
    for (size_t p = 0; p < programs.size(); ++p) seconds[p].push_back(TimeStart(programs[p]));
  }
  for (std::vector<double>& s : seconds) std::sort(s.begin(), s.end());
  const double floor = seconds[0][starts / 2], p4d = seconds[1][starts / 2], torch = seconds[2][starts / 2];
  fmt::print("start of `PROGRAM --version`, median of {}:\n", starts);
  fmt::print("| floor (/bin/true) | {:.1f} ms |\n", 1000 * floor);
  fmt::print("| p4d | {:.1f} ms | ratio {:.0f} |\n", 1000 * p4d, p4d / floor);
  fmt::print("| {} (libtorch; all commands) | {:.1f} ms | ratio {:.0f} |\n", kTorchProgram, 1000 * torch, torch / floor);
  if (!args.json.empty()) {
    WriteSummary({{"benchmark", "startup"}, {"starts", starts}, {"floor_ms", 1000 * floor}, {"p4d_ms", 1000 * p4d},
                  {"p4d_train_ms", 1000 * torch}, {"p4d_ratio", p4d / floor}, {"p4d_train_ratio", torch / floor}},
                 args.json);
  }
}

}  // namespace

void AddBenchCommand(CLI::App* app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* sub = app->add_subcommand("bench", "Benchmarks, each reported as a ratio to a floor measured in the same run.");
  sub->add_option("WHAT", args->what, "Benchmark to run: lift, calib, track, segment, train, batch, import or startup")
      ->required()
      ->check(CLI::IsMember({"lift", "calib", "track", "segment", "train", "batch", "import", "startup"}));
  sub->add_option("--entries", args->entries, "batch: episodes of the throughput dataset, >= 1")->capture_default_str();
  sub->add_option("--rounds", args->rounds, "batch: rounds of floor, 1 worker, 2 workers (medians reported), >= 1")
      ->capture_default_str();
  sub->add_option("--short-frames", args->short_frames, "batch: frames of the memory check's short episode")
      ->capture_default_str();
  sub->add_option("--long-frames", args->long_frames, "batch: frames of its long episode")->capture_default_str();
  sub->add_option("--frames", args->frames, "import: frames of the bag (at most the episode's)")
      ->capture_default_str();
  sub->add_option("--threads", args->threads, "train: torch threads (1 = per core)")->capture_default_str();
  sub->add_option("--scene", args->scene,
                  "calib: the AprilTag board scene (default samples/scenes/apriltag_board.xml); track, segment: the "
                  "episode (default samples/apriltag_board); import: the episode whose first camera becomes the bag "
                  "(default ../shared/data/tum_fr3_teddy_part, else samples/apriltag_board)");
  sub->add_option("--width", args->width, "Frame width, pixels")->capture_default_str();
  sub->add_option("--height", args->height, "Frame height, pixels")->capture_default_str();
  sub->add_option("--min-time-s", args->min_time_s, "Minimum time per repetition, seconds")->capture_default_str();
  sub->add_option("--repetitions", args->repetitions, "Repetitions (the median is reported)")->capture_default_str();
  sub->add_option("--json", args->json, "Also write the results as JSON to this file");
  sub->callback([args] {
    if (args->what == "calib") {
      RunBenchCalib(*args);
    } else if (args->what == "track") {
      RunBenchTrack(*args);
    } else if (args->what == "segment") {
      RunBenchSegment(*args);
    } else if (args->what == "train") {
      RunBenchTrain(args->repetitions, args->threads, args->json);
    } else if (args->what == "batch") {
      RunBenchBatch(*args);
    } else if (args->what == "import") {
      RunBenchImport(*args);
    } else if (args->what == "startup") {
      RunBenchStartup(*args);
    } else {
      RunBenchLift(*args);
    }
  });
}

}  // namespace p4d::cli

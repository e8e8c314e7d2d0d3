// p4d bench lift: lifting speed against a floor measured in the same run (Google Benchmark does the timing).
#include <cstdio>

#include <benchmark/benchmark.h>
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/error.h"
#include "geometry/lift.h"
#include "geometry/synthetic_scene.h"

namespace p4d::cli {
namespace {

struct BenchArgs {
  std::string what;
  int width = 640;
  int height = 480;
  double min_time_s = 0.2;
  int repetitions = 9;
  std::string json;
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

void RunBenchLift(const BenchArgs& args) {
  CheckOption(args.min_time_s > 0, "bench", "min_time_s", args.min_time_s, "must be > 0");
  CheckOption(args.repetitions >= 1, "bench", "repetitions", args.repetitions, "must be >= 1");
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

  const double floor_ms = reporter.medians_ms.at("floor_read_depth_write_xyz");
  const double lift_ms = reporter.medians_ms.at("lift_depth_image");
  const double rays_ms = reporter.medians_ms.at("ray_table_once_per_camera");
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

}  // namespace

void AddBenchCommand(CLI::App* app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* sub = app->add_subcommand("bench", "Benchmarks, each reported as a ratio to a floor measured in the same run.");
  sub->add_option("WHAT", args->what, "Benchmark to run: lift")->required()->check(CLI::IsMember({"lift"}));
  sub->add_option("--width", args->width, "Frame width, pixels")->capture_default_str();
  sub->add_option("--height", args->height, "Frame height, pixels")->capture_default_str();
  sub->add_option("--min-time-s", args->min_time_s, "Minimum time per repetition, seconds")->capture_default_str();
  sub->add_option("--repetitions", args->repetitions, "Repetitions (the median is reported)")->capture_default_str();
  sub->add_option("--json", args->json, "Also write the results as JSON to this file");
  sub->callback([args] { RunBenchLift(*args); });
}

}  // namespace p4d::cli

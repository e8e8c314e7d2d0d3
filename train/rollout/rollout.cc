#include "train/rollout/rollout.h"

#include <ATen/Parallel.h>
#include <fmt/core.h>
#include <torch/script.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "tracks/sim/sim_demos.h"
#include "tracks/sim/sim_render.h"

namespace p4d {
namespace fs = std::filesystem;

namespace {

constexpr uint64_t kRolloutSeedSalt = 0x7011ull;  // initial states of rollouts: not those of the demonstrations
constexpr double kWilsonZ = 1.96;                 // 95 % two-sided
constexpr int kVideoScale = 2;                    // video frames at twice the rendered size
constexpr double kVideoFps = 20;

struct LoadedPolicy {
  torch::jit::Module module;
  std::vector<int> cameras;  // model camera ids, in input order
  int proprio_dim = 0, action_dim = 0, horizon = 0;
};

LoadedPolicy LoadPolicy(const std::string& path, const SimModel& model, int num_robot_joints) {
  LoadedPolicy policy;
  try {
    policy.module = torch::jit::load(path);
  } catch (const c10::Error&) {
    throw InputError(path, "file", "a P4D policy (policy.pt of p4d train)", "an unreadable file");
  }
  if (!policy.module.hasattr("config_json") || !policy.module.hasattr("cameras")) {
    throw InputError(path, "config_json", "a P4D policy (policy.pt of p4d train)", "none");
  }
  const nlohmann::json config = nlohmann::json::parse(policy.module.attr("config_json").toStringRef());
  policy.proprio_dim = config.at("proprio_dim").get<int>();
  policy.action_dim = config.at("action_dim").get<int>();
  policy.horizon = config.at("horizon").get<int>();
  for (const c10::IValue& name : policy.module.attr("cameras").toList()) {
    const int camera = model.FindCamera(name.toStringRef());
    if (camera < 0) throw InputError(path, "cameras", "cameras of " + model.source(), "'" + name.toStringRef() + "'");
    policy.cameras.push_back(camera);
  }
  if (policy.proprio_dim != num_robot_joints || policy.action_dim != num_robot_joints) {
    throw InputError(path, "config.proprio_dim / action_dim",
                     std::to_string(num_robot_joints) + " (the task's robot joints, as the demonstrations')",
                     std::to_string(policy.proprio_dim) + " / " + std::to_string(policy.action_dim));
  }
  policy.module.eval();
  return policy;
}

// The policy's images [1, C, 3, h, w] at the model's current state.
torch::Tensor RenderObservation(SimRenderer* renderer, const std::vector<int>& cameras, int width, int height,
                                cv::Mat* first_camera_bgr) {
  torch::Tensor images = torch::empty({1, static_cast<int64_t>(cameras.size()), 3, height, width}, torch::kUInt8);
  for (size_t c = 0; c < cameras.size(); ++c) {
    const SimImages view = renderer->Render(cameras[c]);
    const torch::Tensor hwc =
        torch::from_blob(const_cast<uint8_t*>(view.color.rgb.data()), {height, width, 3}, torch::kUInt8);
    images[0][c].copy_(hwc.permute({2, 0, 1}));
    if (c == 0 && first_camera_bgr != nullptr) {
      const cv::Mat rgb(height, width, CV_8UC3, const_cast<uint8_t*>(view.color.rgb.data()));
      cv::cvtColor(rgb, *first_camera_bgr, cv::COLOR_RGB2BGR);
    }
  }
  return images;
}

// Video of the first episodes, written under a temporary name with the container's extension and renamed; removed
// if Finish() is not reached.
class RolloutVideo {
 public:
  RolloutVideo(const std::string& folder, int width, int height) {
    size_ = cv::Size(width * kVideoScale, height * kVideoScale);
    file_ = std::make_unique<AtomicFile>((fs::path(folder) / "rollouts.mp4").string(), ".mp4");
    writer_.open(file_->temp_path(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('a', 'v', 'c', '1'), kVideoFps, size_);
    if (!writer_.isOpened()) {  // no H.264 encoder: Motion JPEG in an AVI
      file_ = std::make_unique<AtomicFile>((fs::path(folder) / "rollouts.avi").string(), ".avi");
      writer_.open(file_->temp_path(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), kVideoFps, size_);
    }
    if (!writer_.isOpened()) throw InputError(file_->final_path(), "file", "a writable video", "cannot open");
  }
  void Write(const cv::Mat& bgr, const std::string& caption) {
    cv::Mat frame;
    cv::resize(bgr, frame, size_, 0, 0, cv::INTER_NEAREST);
    cv::putText(frame, caption, {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    writer_.write(frame);
  }
  std::string Finish() {
    writer_.release();
    file_->Commit();
    return file_->final_path();
  }

 private:
  cv::Size size_;
  std::unique_ptr<AtomicFile> file_;  // declared before the writer: released before its temporary file is removed
  cv::VideoWriter writer_;
};

struct EpisodeContext {
  SimModel* model = nullptr;
  const SimTask* task = nullptr;
  const RolloutOptions* options = nullptr;
  LoadedPolicy* policy = nullptr;
  SimRenderer* renderer = nullptr;
  std::vector<int> joint_addresses;               // robot joints' qpos addresses, in proprio order
  std::vector<std::pair<double, double>> limits;  // their ranges (or ±inf)
  int max_frames = 0;
  double query_ms = 0;
  int queries = 0;
};

RolloutEpisode RunEpisode(EpisodeContext* ctx, int index, RolloutVideo* video) {
  const RolloutOptions& o = *ctx->options;
  SimModel* model = ctx->model;
  RolloutEpisode episode;
  episode.seed = EpisodeSeed(o.seed, index, kRolloutSeedSalt);
  std::vector<double> qpos = RandomInitialState(*ctx->task, *model, episode.seed);
  SimGraspRule rule(*ctx->task, *model);
  const double fps = ctx->task->motion.fps;
  rule.Update(model, &qpos, 0);
  const int P = static_cast<int>(ctx->joint_addresses.size());
  const int execute = std::min(o.execute_steps, ctx->policy->horizon);
  int frame = 0;
  cv::Mat view;
  while (frame + 1 < ctx->max_frames && !episode.success) {
    const auto start = std::chrono::steady_clock::now();
    const torch::Tensor images =
        RenderObservation(ctx->renderer, ctx->policy->cameras, o.width, o.height, video != nullptr ? &view : nullptr);
    torch::Tensor proprio = torch::empty({1, P});
    for (int j = 0; j < P; ++j) proprio[0][j] = qpos[ctx->joint_addresses[j]];
    torch::Tensor actions;
    {
      torch::NoGradGuard no_grad;
      actions = ctx->policy->module.forward({images, proprio}).toTensor().contiguous();  // [1, H, A]
    }
    ctx->query_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ++ctx->queries;
    for (int k = 0; k < execute && frame + 1 < ctx->max_frames; ++k) {
      if (video != nullptr) video->Write(view, fmt::format("episode {}  frame {}", index, frame));
      for (int j = 0; j < P; ++j) {
        const double target = actions[0][k][j].item<double>();
        qpos[ctx->joint_addresses[j]] = std::clamp(target, ctx->limits[j].first, ctx->limits[j].second);
      }
      ++frame;
      rule.Update(model, &qpos, frame / fps);
      if (video != nullptr) RenderObservation(ctx->renderer, ctx->policy->cameras, o.width, o.height, &view);
      if (!rule.holding() && TaskSucceeded(*ctx->task, *model, qpos, &episode.final_measure)) {
        episode.success = true;
        break;
      }
    }
  }
  if (!episode.success) TaskSucceeded(*ctx->task, *model, qpos, &episode.final_measure);
  if (video != nullptr) {
    for (int hold = 0; hold < static_cast<int>(kVideoFps / 2); ++hold) {
      video->Write(view, fmt::format("episode {}: {}", index, episode.success ? "success" : "failure"));
    }
  }
  episode.frames = frame + 1;
  episode.grasps = rule.grasps_started();
  return episode;
}

}  // namespace

void WilsonInterval(int successes, int trials, double* low, double* high) {
  if (trials <= 0) {
    *low = 0;
    *high = 1;
    return;
  }
  const double n = trials, p = successes / n, z2 = kWilsonZ * kWilsonZ;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = kWilsonZ * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n);
  *low = std::max(0.0, centre - half);
  *high = std::min(1.0, centre + half);
}

RolloutSummary RunRollout(const std::string& policy_path, SimModel* model, const SimTask& task,
                          const std::string& out_folder, const RolloutOptions& options, Progress* progress) {
  options.Check();
  CheckTask(task, *model);
  if (options.threads > 0) at::set_num_threads(options.threads);
  const std::vector<int> joints = RobotJoints(*model, task.robot_root_body);
  LoadedPolicy policy = LoadPolicy(policy_path, *model, static_cast<int>(joints.size()));
  SimRenderOptions render;
  render.width = options.width;
  render.height = options.height;
  SimRenderer renderer(model, render);
  EpisodeContext ctx;
  ctx.model = model;
  ctx.task = &task;
  ctx.options = &options;
  ctx.policy = &policy;
  ctx.renderer = &renderer;
  for (const SimJointInfo& joint : JointInfo(*model, joints)) {
    ctx.joint_addresses.push_back(joint.qpos_address);
    ctx.limits.emplace_back(joint.lower, joint.upper);
  }
  ctx.max_frames =
      static_cast<int>(std::lround(task.motion.duration_s * task.rollout_duration_factor * task.motion.fps)) + 1;
  CreateOutputFolders(out_folder);  // removed if the run fails
  std::unique_ptr<RolloutVideo> video;
  if (options.video_episodes > 0) video = std::make_unique<RolloutVideo>(out_folder, options.width, options.height);
  RolloutSummary summary;
  ProgressStart(progress, "rollout", options.episodes);
  for (int e = 0; e < options.episodes; ++e) {
    summary.episodes.push_back(RunEpisode(&ctx, e, e < options.video_episodes ? video.get() : nullptr));
    summary.successes += summary.episodes.back().success;
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  summary.success_rate = static_cast<double>(summary.successes) / options.episodes;
  WilsonInterval(summary.successes, options.episodes, &summary.ci_low, &summary.ci_high);
  summary.ms_per_step = ctx.queries > 0 ? ctx.query_ms / ctx.queries : 0;
  if (video) summary.video = video->Finish();
  return summary;
}

}  // namespace p4d

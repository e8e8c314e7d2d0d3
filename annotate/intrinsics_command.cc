// p4d intrinsics RIG_OR_EPISODE --camera NAME --format opencv|ros -o FILE: a rig camera's intrinsics in the formats
// of other tools (OpenCV FileStorage YAML, ROS camera_info YAML). The reverse direction is the rig file's
// `intrinsics_file` field.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/error.h"
#include "geometry/episode.h"
#include "geometry/rig.h"

namespace p4d::cli {
namespace {

struct IntrinsicsArgs {
  std::string input;
  std::string camera;
  std::string format = "opencv";
  std::string output;
};

void RunIntrinsics(const IntrinsicsArgs& args) {
  if (args.format != "opencv" && args.format != "ros") {
    throw InputError("p4d intrinsics: --format: expected opencv or ros, found '" + args.format + "'");
  }
  const Rig rig = std::filesystem::is_directory(args.input) ? OpenEpisode(args.input).rig : ReadRig(args.input);
  CheckOutputFile("-o", args.output,
                  {args.input, (std::filesystem::path(args.input) / "rig.yaml").string(),
                   (std::filesystem::path(args.input) / "intrinsics.yaml").string()});
  const RigCamera* camera = args.camera.empty() ? &rig.cameras.front() : rig.Find(args.camera);
  if (camera == nullptr) throw InputError(args.input, "--camera", "a camera of the rig", "'" + args.camera + "'");
  if (args.format == "opencv") {
    WriteOpenCvIntrinsics(camera->intrinsics, args.output);
  } else {
    WriteRosCameraInfo(camera->intrinsics, camera->name, args.output);
  }
  fmt::print("wrote {} ({} intrinsics of camera '{}')\n", args.output, args.format, camera->name);
}

}  // namespace

void AddIntrinsicsCommand(CLI::App* app) {
  auto args = std::make_shared<IntrinsicsArgs>();
  CLI::App* sub = app->add_subcommand("intrinsics", "Write a camera's intrinsics as OpenCV FileStorage or ROS "
                                                    "camera_info YAML.");
  sub->add_option("RIG", args->input, "Rig file, or episode folder")->required();
  sub->add_option("--camera", args->camera, "Camera name (default: the first camera)");
  sub->add_option("--format", args->format, "opencv or ros")->capture_default_str();
  sub->add_option("-o,--output", args->output, "Output YAML file")->required();
  sub->callback([args] { RunIntrinsics(*args); });
}

}  // namespace p4d::cli

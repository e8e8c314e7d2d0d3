// Headless rendering of a MuJoCo model's cameras on the CPU: RGB, metric depth and per-pixel geom ids.
//
// The OpenGL context comes from EGL on Mesa's surfaceless platform (llvmpipe), so no display and no GPU are
// needed. Multisampling is turned off so that depth and segmentation are exact per pixel. MuJoCo's conventions
// are converted to the project's: images are flipped to top-down rows; depth is the camera z in metres, from the
// 24-bit z-buffer as z = n / (1 - d (1 - n/f)) with n, f = znear, zfar x extent (0 where nothing was drawn);
// cameras, which look along -z with y up in MuJoCo, get OpenCV axes (x right, y down, z forward) in
// `WorldFromCamera`. Intrinsics follow from the camera's fovy: fx = fy = (H/2) / tan(fovy/2), principal point at
// the image centre ((W-1)/2, (H-1)/2 in OpenCV's pixel-centre convention), no distortion.
//
// One SimRenderer owns one OpenGL context and renders from the model's current state (SimModel::SetState).
// Not thread-safe; one per thread.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "core/options.h"
#include "geometry/camera.h"
#include "geometry/image.h"
#include "geometry/rig.h"
#include "tracks/sim/sim_model.h"

namespace p4d {

// MuJoCo's geom groups (mjNGROUP): 0 to kSimGeomGroups - 1.
constexpr int kSimGeomGroups = 6;

struct SimRenderOptions {
  int width = 320;
  int height = 240;
  // Geom groups drawn (MuJoCo's mjvOption.geomgroup). Default: MuJoCo's default groups 0-2.
  std::vector<int> geom_groups = {0, 1, 2};
  double depth_scale_m = 1e-4;  // of written 16-bit depth PNGs and of the rig file

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"width", &width, "Image width, pixels, [16, 4096]", Between(16, 4096)});
    visit(Field<int>{"height", &height, "Image height, pixels, [16, 4096]", Between(16, 4096)});
    visit(Field<std::vector<int>>{"geom_groups", &geom_groups, "MuJoCo geom groups drawn, each in [0, 5]",
                                  Between(0, kSimGeomGroups - 1)});
    visit(Field<double>{"depth_scale_m", &depth_scale_m, "Metres per unit of the 16-bit depth PNGs, (0, 0.01]",
                        AboveUpTo(0, 0.01)});
  }
  void Check() const { CheckFields(*this, "SimRenderOptions"); }
};

struct SimImages {
  int width = 0;
  int height = 0;
  ColorImage color;
  std::vector<float> depth_m;  // [H, W] camera z in metres, 0 = nothing drawn
  std::vector<int32_t> geom;   // [H, W] geom id drawn at the pixel, -1 = none
};

class SimRenderer {
 public:
  // Creates the EGL context and MuJoCo's render context for `model`. Throws InputError when no headless OpenGL
  // context can be created (the message names EGL and what failed).
  SimRenderer(SimModel* model, const SimRenderOptions& options);
  ~SimRenderer();
  SimRenderer(const SimRenderer&) = delete;
  SimRenderer& operator=(const SimRenderer&) = delete;

  // Renders model camera `camera` at the model's current state.
  SimImages Render(int camera);
  CameraIntrinsics Intrinsics(int camera) const;
  // World pose of the camera (OpenCV axes) at the model's current state.
  Eigen::Isometry3d WorldFromCamera(int camera) const;
  // True when geom `geom` is drawn under the options (its group is enabled and it is not fully transparent).
  bool IsDrawn(int geom) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Model cameras by name (all when `names` is empty). Throws InputError naming an unknown camera.
std::vector<int> ResolveCameras(const SimModel& model, const std::vector<std::string>& names);

// A rig camera from rendered poses: static when every pose is the same, else per-frame poses (frame f -> poses[f])
// with a pose file `<name>_poses.txt`.
RigCamera MakeSimRigCamera(const std::string& name, const CameraIntrinsics& intrinsics, double depth_scale_m,
                           const std::vector<Eigen::Isometry3d>& poses);

// True when `geom` is drawn with these geom groups and is not fully transparent (what SimRenderer::IsDrawn says).
bool IsGeomDrawn(const SimModel& model, int geom, const std::vector<int>& geom_groups);

}  // namespace p4d

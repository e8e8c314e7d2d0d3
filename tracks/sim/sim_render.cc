#include "tracks/sim/sim_render.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include "core/error.h"
#include "tracks/sim/sim_internal.h"

namespace p4d {

static_assert(kSimGeomGroups == mjNGROUP, "SimRenderOptions.geom_groups: MuJoCo's number of geom groups");

namespace {

// A current EGL context without a surface (MuJoCo renders into its own offscreen framebuffer).
class EglContext {
 public:
  EglContext() {
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (get_platform_display != nullptr) {
      display_ = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    }
    if (display_ == EGL_NO_DISPLAY) display_ = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    EGLint major = 0, minor = 0;
    if (display_ == EGL_NO_DISPLAY || eglInitialize(display_, &major, &minor) != EGL_TRUE) {
      Fail("eglInitialize (surfaceless Mesa platform)");
    }
    const EGLint attributes[] = {EGL_RED_SIZE,     8,  EGL_GREEN_SIZE,   8,
                                 EGL_BLUE_SIZE,    8,  EGL_ALPHA_SIZE,   8,
                                 EGL_DEPTH_SIZE,   24, EGL_STENCIL_SIZE, 8,
                                 EGL_COLOR_BUFFER_TYPE, EGL_RGB_BUFFER,
                                 EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                                 EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                 EGL_NONE};
    EGLConfig config;
    EGLint count = 0;
    if (eglChooseConfig(display_, attributes, &config, 1, &count) != EGL_TRUE || count < 1) {
      Fail("eglChooseConfig (8-bit RGBA, 24-bit depth, pbuffer, desktop OpenGL)");
    }
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) Fail("eglBindAPI(EGL_OPENGL_API)");
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, nullptr);
    if (context_ == EGL_NO_CONTEXT) Fail("eglCreateContext");
    MakeCurrent();
  }
  ~EglContext() {
    if (context_ != EGL_NO_CONTEXT) {
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(display_, context_);
    }
    if (display_ != EGL_NO_DISPLAY) eglTerminate(display_);
  }
  void MakeCurrent() {
    if (eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) != EGL_TRUE) Fail("eglMakeCurrent");
  }

 private:
  [[noreturn]] void Fail(const char* what) {
    throw InputError("headless OpenGL: " + std::string(what) + " failed (EGL error 0x" +
                     [] {
                       char hex[16];
                       std::snprintf(hex, sizeof(hex), "%04x", eglGetError());
                       return std::string(hex);
                     }() +
                     "); Mesa's EGL (libegl-mesa0, libgl1-mesa-dri) is needed, scripts/setup.sh installs it");
  }
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

struct SimRenderer::Impl {
  SimModel* model = nullptr;
  SimRenderOptions options;
  EglContext egl;
  mjvOption option;
  mjvScene scene;
  mjrContext context;
  mjvCamera camera;
  std::vector<unsigned char> rgb;
  std::vector<float> depth;

  ~Impl() {
    egl.MakeCurrent();
    mjr_freeContext(&context);
    mjv_freeScene(&scene);
  }
};

SimRenderer::SimRenderer(SimModel* model, const SimRenderOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Check();
  impl_->model = model;
  impl_->options = options;
  mjModel* m = model->impl().model;
  // Exact per-pixel depth and ids: no multisampling; the offscreen buffer must hold the requested size.
  m->vis.quality.offsamples = 0;
  m->vis.global.offwidth = std::max(m->vis.global.offwidth, options.width);
  m->vis.global.offheight = std::max(m->vis.global.offheight, options.height);
  mjv_defaultOption(&impl_->option);
  for (int g = 0; g < mjNGROUP; ++g) impl_->option.geomgroup[g] = 0;
  for (int g : options.geom_groups) impl_->option.geomgroup[g] = 1;
  mjv_defaultScene(&impl_->scene);
  mjv_makeScene(m, &impl_->scene, std::max(1000, 2 * m->ngeom + 100));
  mjr_defaultContext(&impl_->context);
  mjr_makeContext(m, &impl_->context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &impl_->context);
  if (impl_->context.currentBuffer != mjFB_OFFSCREEN) {
    throw InputError("headless OpenGL: MuJoCo could not make its offscreen framebuffer");
  }
  mjv_defaultCamera(&impl_->camera);
  impl_->rgb.resize(3 * static_cast<size_t>(options.width) * options.height);
  impl_->depth.resize(static_cast<size_t>(options.width) * options.height);
}

SimRenderer::~SimRenderer() = default;

bool SimRenderer::IsDrawn(int geom) const { return IsGeomDrawn(*impl_->model, geom, impl_->options.geom_groups); }

std::vector<int> ResolveCameras(const SimModel& model, const std::vector<std::string>& names) {
  std::vector<int> cameras;
  if (names.empty()) {
    for (int c = 0; c < model.num_cameras(); ++c) cameras.push_back(c);
    if (cameras.empty()) throw InputError(model.source(), "camera", "a model with at least one camera", "none");
    return cameras;
  }
  for (const std::string& name : names) {
    const int c = model.FindCamera(name);
    if (c < 0) throw InputError(model.source(), "camera", "the name of a camera of the model", "'" + name + "'");
    cameras.push_back(c);
  }
  return cameras;
}

RigCamera MakeSimRigCamera(const std::string& name, const CameraIntrinsics& intrinsics, double depth_scale_m,
                           const std::vector<Eigen::Isometry3d>& poses) {
  P4D_CHECK(!poses.empty(), "a camera without poses");
  RigCamera camera;
  camera.name = name;
  camera.intrinsics = intrinsics;
  camera.depth_scale_m = depth_scale_m;
  bool moving = false;
  for (const Eigen::Isometry3d& pose : poses) {
    moving |= (pose.matrix() - poses[0].matrix()).cwiseAbs().maxCoeff() > 1e-9;
  }
  if (moving) {
    for (size_t f = 0; f < poses.size(); ++f) camera.world_from_camera_per_frame[static_cast<int64_t>(f)] = poses[f];
    camera.poses_file = name + "_poses.txt";
  } else {
    camera.static_world_from_camera = poses[0];
  }
  return camera;
}

bool IsGeomDrawn(const SimModel& model, int geom, const std::vector<int>& geom_groups) {
  const mjModel* m = model.impl().model;
  P4D_CHECK(geom >= 0 && geom < m->ngeom, "geom id out of range");
  const int group = m->geom_group[geom];
  if (std::find(geom_groups.begin(), geom_groups.end(), group) == geom_groups.end()) return false;
  const int material = m->geom_matid[geom];
  if (m->geom_rgba[4 * geom + 3] <= 0) return false;
  return material < 0 || m->mat_rgba[4 * material + 3] > 0;
}

CameraIntrinsics SimRenderer::Intrinsics(int camera) const {
  const mjModel* m = impl_->model->impl().model;
  P4D_CHECK(camera >= 0 && camera < m->ncam, "camera id out of range");
  CameraIntrinsics intrinsics;
  intrinsics.width = impl_->options.width;
  intrinsics.height = impl_->options.height;
  const double fovy_rad = m->cam_fovy[camera] * M_PI / 180.0;
  intrinsics.fy = 0.5 * impl_->options.height / std::tan(0.5 * fovy_rad);
  intrinsics.fx = intrinsics.fy;
  intrinsics.cx = 0.5 * (impl_->options.width - 1);
  intrinsics.cy = 0.5 * (impl_->options.height - 1);
  return intrinsics;
}

Eigen::Isometry3d SimRenderer::WorldFromCamera(int camera) const {
  const mjData* d = impl_->model->impl().data;
  P4D_CHECK(camera >= 0 && camera < impl_->model->impl().model->ncam, "camera id out of range");
  Eigen::Isometry3d world_from_mujoco_camera = PoseFromMujoco(d->cam_xpos + 3 * camera, d->cam_xmat + 9 * camera);
  // MuJoCo cameras: x right, y up, looking along -z. OpenCV: y down, z forward.
  world_from_mujoco_camera.linear() = world_from_mujoco_camera.linear() * Eigen::Vector3d(1, -1, -1).asDiagonal();
  return world_from_mujoco_camera;
}

SimImages SimRenderer::Render(int camera) {
  const mjModel* m = impl_->model->impl().model;
  mjData* d = impl_->model->impl().data;
  P4D_CHECK(camera >= 0 && camera < m->ncam, "camera id out of range");
  impl_->egl.MakeCurrent();
  const int width = impl_->options.width, height = impl_->options.height;
  const mjrRect viewport = {0, 0, width, height};
  impl_->camera.type = mjCAMERA_FIXED;
  impl_->camera.fixedcamid = camera;
  mjvScene& scene = impl_->scene;
  mjv_updateScene(m, d, &impl_->option, nullptr, &impl_->camera, mjCAT_ALL, &scene);

  SimImages images;
  images.width = width;
  images.height = height;
  images.color.width = width;
  images.color.height = height;
  images.color.rgb.resize(3 * static_cast<size_t>(width) * height);
  images.depth_m.resize(static_cast<size_t>(width) * height);
  images.geom.resize(static_cast<size_t>(width) * height);

  // Colour and depth.
  scene.flags[mjRND_SEGMENT] = 0;
  scene.flags[mjRND_IDCOLOR] = 0;
  mjr_render(viewport, &scene, &impl_->context);
  mjr_readPixels(impl_->rgb.data(), impl_->depth.data(), viewport, &impl_->context);
  const double extent = m->stat.extent;
  const double znear = m->vis.map.znear * extent, zfar = m->vis.map.zfar * extent;
  for (int v = 0; v < height; ++v) {
    const int source_row = height - 1 - v;  // OpenGL rows run bottom-up
    for (int u = 0; u < width; ++u) {
      const size_t source = static_cast<size_t>(source_row) * width + u;
      const size_t target = static_cast<size_t>(v) * width + u;
      for (int k = 0; k < 3; ++k) images.color.rgb[3 * target + k] = impl_->rgb[3 * source + k];
      const double z_buffer = impl_->depth[source];
      images.depth_m[target] =
          z_buffer >= 1.0 ? 0.0f : static_cast<float>(znear / (1.0 - z_buffer * (1.0 - znear / zfar)));
    }
  }

  // Segmentation: each geom drawn in the colour segid + 1 (0 = nothing), decoded through the scene's geoms.
  scene.flags[mjRND_SEGMENT] = 1;
  scene.flags[mjRND_IDCOLOR] = 1;
  mjr_render(viewport, &scene, &impl_->context);
  mjr_readPixels(impl_->rgb.data(), nullptr, viewport, &impl_->context);
  scene.flags[mjRND_SEGMENT] = 0;
  scene.flags[mjRND_IDCOLOR] = 0;
  std::vector<int32_t> geom_of_segment(scene.ngeom + 1, -1);
  for (int i = 0; i < scene.ngeom; ++i) {
    const mjvGeom& geom = scene.geoms[i];
    if (geom.segid >= 0 && geom.segid < scene.ngeom && geom.objtype == mjOBJ_GEOM) {
      geom_of_segment[geom.segid + 1] = geom.objid;
    }
  }
  for (int v = 0; v < height; ++v) {
    const int source_row = height - 1 - v;
    for (int u = 0; u < width; ++u) {
      const size_t source = static_cast<size_t>(source_row) * width + u;
      const uint32_t id = impl_->rgb[3 * source] + (impl_->rgb[3 * source + 1] << 8) +
                          (static_cast<uint32_t>(impl_->rgb[3 * source + 2]) << 16);
      images.geom[static_cast<size_t>(v) * width + u] = id < geom_of_segment.size() ? geom_of_segment[id] : -1;
    }
  }
  return images;
}

}  // namespace p4d

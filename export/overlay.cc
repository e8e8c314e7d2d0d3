#include "export/overlay.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "export/h264_writer.h"
#include "geometry/image.h"

namespace p4d {
namespace fs = std::filesystem;

namespace {

constexpr int kPaletteLevels = 256;
constexpr double kBehindCameraM = 1e-6;  // points closer than this in front of the camera are not drawn
const cv::Scalar kHiddenGrey(160, 160, 160);
const cv::Scalar kLegendBackground(30, 30, 30);
const cv::Scalar kLegendText(235, 235, 235);
constexpr int kH264Crf = 23;  // x264's default constant rate factor

struct Projection {
  cv::Point2f pixel;    // in the scaled image
  bool inside = false;  // in front of the camera and within the image
};

// One drawn camera: its projections, files and running shares.
struct CameraDrawing {
  int camera = 0;
  int camera_in_tracks = -1;  // index in tracks.camera_names, -1 = none
  int scale = 1;
  // The drawn tracks' projections of the last trail_frames + 1 frames, frame t in row t % rows: memory does not grow
  // with the episode's length.
  std::vector<Projection> projections;  // [rows, shown]
  int rows = 1;
  const Projection* Row(int t, int shown) const { return &projections[static_cast<size_t>(t % rows) * shown]; }
  std::string video_path;
  std::vector<std::string> still_paths;
  std::string stats_path;  // the camera's drawn shares, written before its video: a resumed run reports them
  bool complete = false;  // video, stills and stats already there
  double visible_sum = 0, inside_sum = 0;
};

const char* VideoExtension(VideoCodec codec) { return codec == VideoCodec::kH264 ? ".mp4" : ".avi"; }

// A video's encoding, on a thread of its own beside the drawing and the other videos' (issue 25: libx264 was a sixth
// of `p4d annotate`, and one thread encoding every camera's video held the drawing up; where cores are free they
// overlap). Frames are encoded in the order given by the video's one encoder, so the bytes are those of encoding in
// line. A bounded queue (kQueuedFrames) keeps memory flat. A failure of the
// encoding (a full disk) is thrown to the drawing thread at its next Push or Drain; destroying the queue drops what
// is not encoded yet and joins the thread (a failed run).
class EncodeQueue {
 public:
  EncodeQueue() : thread_([this] { Run(); }) {}
  ~EncodeQueue() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      tasks_.clear();
    }
    changed_.notify_all();
    thread_.join();
  }
  EncodeQueue(const EncodeQueue&) = delete;
  EncodeQueue& operator=(const EncodeQueue&) = delete;

  void Push(std::function<void()> task) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return tasks_.size() < kQueuedFrames || error_; });
    if (error_) std::rethrow_exception(error_);
    tasks_.push_back(std::move(task));
    changed_.notify_all();
  }
  // Waits until every task pushed so far is done.
  void Drain() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return (tasks_.empty() && !busy_) || error_; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  static constexpr size_t kQueuedFrames = 2;  // frames drawn and waiting to be encoded
  void Run() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      changed_.wait(lock, [this] { return stop_ || !tasks_.empty(); });
      if (stop_) return;
      std::function<void()> task = std::move(tasks_.front());
      tasks_.pop_front();
      busy_ = true;
      lock.unlock();
      std::exception_ptr error;
      try {
        task();
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      busy_ = false;
      if (error && !error_) error_ = error;
      changed_.notify_all();
    }
  }
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::function<void()>> tasks_;
  bool busy_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: started once the rest is set up
};

// Writes a video under a temporary name with the container's extension, renamed into place by Finish(); removed if
// Finish() is not reached. H.264 goes through FFmpeg's libraries with the chosen x264 preset (h264_writer.h), which
// report their errors (a write that fails, a full disk, fails the trailer's write); MJPEG through OpenCV's writer,
// which reports none: Finish() reads the frame count of the finished file back, so a video cut short is an error,
// not an output. (Reading an H.264 video back opened FFmpeg's decoder with a thread per core: ~10 MB for nothing.) Frames are encoded on the
// video's own thread (EncodeQueue); the frame handed to Write must not change afterwards (cv::Mat shares its pixels).
class VideoOut {
 public:
  VideoOut(const std::string& path, VideoCodec codec, const OverlayOptions& options, cv::Size size)
      : file_(path, VideoExtension(codec)) {
    if (codec == VideoCodec::kH264) {
      h264_ = std::make_unique<H264Writer>(file_.temp_path(), options.fps, size.width, size.height,
                                           ChoiceName(kVideoPresetChoices, options.video_preset), kH264Crf);
      return;
    }
    writer_.open(file_.temp_path(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), options.fps, size);
    if (!writer_.isOpened()) throw InputError(path, "file", "a writable video", "cannot open");
  }
  void Write(const cv::Mat& image) {
    queue_.Push([this, image] {
      if (h264_) {
        h264_->Write(image.data, image.step);
      } else {
        writer_.write(image);
      }
    });
    ++frames_;
  }
  void Finish() {
    queue_.Drain();
    if (h264_) {  // FFmpeg reports a failed write (a full disk) itself: Finish throws
      h264_->Finish();
      h264_.reset();
      file_.Commit();
      return;
    }
    writer_.release();
    cv::VideoCapture written(file_.temp_path(), cv::CAP_FFMPEG);
    const double frames = written.isOpened() ? written.get(cv::CAP_PROP_FRAME_COUNT) : 0;
    written.release();
    if (frames != frames_) {
      throw InputError(file_.final_path(), "video", "a complete video of " + std::to_string(frames_) + " frames",
                       std::to_string(static_cast<int64_t>(frames)) + " frames written (is the disk full?)");
    }
    file_.Commit();
  }

 private:
  AtomicFile file_;  // declared first: the writers are released before the temporary file is removed
  std::unique_ptr<H264Writer> h264_;
  cv::VideoWriter writer_;
  int64_t frames_ = 0;
  EncodeQueue queue_;  // last: a failed run stops the encoding before the writers are destroyed
};

// The codec used: H.264 when asked for and FFmpeg has libx264, else MJPEG with the reason.
VideoCodec ChooseCodec(const OverlayOptions& options, std::string* fallback) {
  if (options.codec == VideoCodec::kMjpeg) return VideoCodec::kMjpeg;
  if (H264Available()) return VideoCodec::kH264;
  *fallback = "FFmpeg has no libx264 encoder";
  return VideoCodec::kMjpeg;
}

// Frame t's projections of the drawn tracks into the scaled image, into its row of d's projections.
void ProjectFrame(const Episode& episode, const Tracks& tracks, const RigCamera& camera, const std::vector<int>& drawn,
                  int t, CameraDrawing* d) {
  const int shown = static_cast<int>(drawn.size());
  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  Projection* row = &d->projections[static_cast<size_t>(t % d->rows) * shown];
  const Eigen::Isometry3d camera_from_world = camera.WorldFromCamera(episode.frames[t]).inverse();
  for (int i = 0; i < shown; ++i) {
    const Eigen::Vector3d p = camera_from_world * tracks.point(t, drawn[i]).cast<double>();
    Projection& q = row[i];
    q = Projection{};
    if (p.z() <= kBehindCameraM) continue;
    const Eigen::Vector2d pixel = camera.intrinsics.Project(p);
    // Pixel centres: x in the camera image is (x + 0.5) scale - 0.5 in the scaled one.
    q.pixel = cv::Point2f(static_cast<float>((pixel.x() + 0.5) * d->scale - 0.5),
                          static_cast<float>((pixel.y() + 0.5) * d->scale - 0.5));
    q.inside = pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() < height - 0.5;
  }
}

cv::Scalar PaletteColour(const cv::Mat& palette, int level) {
  const cv::Vec3b colour = palette.at<cv::Vec3b>(0, level);
  return cv::Scalar(colour[0], colour[1], colour[2]);
}

// How the tracks are drawn: which of them (track indices), with which options and trail colours.
struct TrackStyle {
  const std::vector<int>& drawn;
  const OverlayOptions& options;
  const cv::Mat& palette;  // kPaletteLevels BGR colours, older to now
};

// One camera's frame being drawn: its image, and the drawn points inside it and visible among them.
struct DrawnFrame {
  cv::Mat image;
  int inside_count = 0;
  int visible_count = 0;
};

// Draws frame t's trails, dots (visible(t, track index)) and grey squares (hidden) of one camera into frame->image;
// counts the drawn points inside the image and the visible ones among them.
template <typename Visible>
void DrawTracks(const CameraDrawing& d, int t, const TrackStyle& style, const Visible& visible, DrawnFrame* frame) {
  const OverlayOptions& options = style.options;
  const cv::Mat& palette = style.palette;
  cv::Mat* image = &frame->image;
  const int shown = static_cast<int>(style.drawn.size());
  const int radius = 1 + d.scale, half = 1 + d.scale;
  for (int i = 0; i < shown; ++i) {
    const Projection& now = d.Row(t, shown)[i];
    const int first = std::max(0, t - options.trail_frames);
    for (int s = first + 1; s <= t; ++s) {
      const Projection& a = d.Row(s - 1, shown)[i];
      const Projection& b = d.Row(s, shown)[i];
      if (!a.inside || !b.inside) continue;
      const int level = options.trail_frames > 0 ? (kPaletteLevels - 1) * (s - first) / std::max(1, t - first)
                                                 : kPaletteLevels - 1;
      cv::line(*image, a.pixel, b.pixel, PaletteColour(palette, level), d.scale, cv::LINE_AA);
    }
    if (!now.inside) continue;
    ++frame->inside_count;
    if (visible(t, style.drawn[i])) {
      ++frame->visible_count;
      cv::circle(*image, now.pixel, radius, PaletteColour(palette, kPaletteLevels - 1), cv::FILLED, cv::LINE_AA);
    } else {
      cv::rectangle(*image, now.pixel - cv::Point2f(half, half), now.pixel + cv::Point2f(half, half), kHiddenGrey, 1);
    }
  }
}

// The legend in the top-left corner: a visible dot, a hidden square, the trail's colour ramp from older to now.
void DrawLegend(const OverlayOptions& options, const cv::Mat& palette, int scale, cv::Mat* image) {
  const double font = 0.35 * scale;
  const int line = 14 * scale, pad = 4 * scale, ramp = 60 * scale;
  const cv::Rect box(0, 0, std::min(image->cols, 150 * scale), std::min(image->rows, 3 * line + 2 * pad));
  cv::Mat roi = (*image)(box);
  cv::addWeighted(roi, 0.35, cv::Mat(roi.size(), roi.type(), kLegendBackground), 0.65, 0, roi);
  const int x = pad + 4 * scale;
  cv::circle(*image, cv::Point(x, pad + line / 2), 1 + scale, PaletteColour(palette, kPaletteLevels - 1), cv::FILLED,
             cv::LINE_AA);
  cv::putText(*image, "visible", cv::Point(x + 8 * scale, pad + line * 3 / 4), cv::FONT_HERSHEY_SIMPLEX, font,
              kLegendText, 1, cv::LINE_AA);
  cv::rectangle(*image, cv::Point(x - 1 - scale, pad + line * 3 / 2 - 1 - scale),
                cv::Point(x + 1 + scale, pad + line * 3 / 2 + 1 + scale), kHiddenGrey, 1);
  cv::putText(*image, "hidden", cv::Point(x + 8 * scale, pad + line * 7 / 4), cv::FONT_HERSHEY_SIMPLEX, font,
              kLegendText, 1, cv::LINE_AA);
  for (int k = 0; k < ramp; ++k) {
    const int y = pad + line * 5 / 2;
    cv::line(*image, cv::Point(x - 2 + k, y - 2 * scale), cv::Point(x - 2 + k, y + 2 * scale),
             PaletteColour(palette, (kPaletteLevels - 1) * k / std::max(1, ramp - 1)), 1);
  }
  cv::putText(*image, "trail " + std::to_string(options.trail_frames) + " fr",
              cv::Point(x + ramp + 2 * scale, pad + line * 11 / 4), cv::FONT_HERSHEY_SIMPLEX, font, kLegendText, 1,
              cv::LINE_AA);
}

// The drawn tracks' indices: at most max_drawn_points of num_points, evenly spaced.
std::vector<int> DrawnIndices(int num_points, const OverlayOptions& options) {
  const int shown = std::min(num_points, options.max_drawn_points);
  std::vector<int> drawn;
  for (int i = 0; i < shown; ++i) drawn.push_back(static_cast<int>(static_cast<int64_t>(i) * num_points / shown));
  return drawn;
}

// The drawn cameras: every camera, or the named ones. Throws InputError for a name the rig lacks.
std::vector<int> DrawnCameras(const Episode& episode, const OverlayOptions& options) {
  std::vector<int> cameras;
  if (options.cameras.empty()) {
    for (int c = 0; c < episode.num_cameras(); ++c) cameras.push_back(c);
  }
  for (const std::string& name : options.cameras) {
    int index = -1;
    for (int c = 0; c < episode.num_cameras(); ++c) {
      if (episode.rig.cameras[c].name == name) index = c;
    }
    if (index < 0) throw InputError(episode.path + "/rig.yaml", "cameras", "a camera named '" + name + "'", "none");
    cameras.push_back(index);
  }
  return cameras;
}

// Images tiled left to right, each resized to the tallest one's height.
cv::Mat SideBySide(const std::vector<cv::Mat>& images) {
  int height = 0;
  for (const cv::Mat& image : images) height = std::max(height, image.rows);
  std::vector<cv::Mat> row;
  for (const cv::Mat& image : images) {
    cv::Mat resized;
    const int width = static_cast<int>(std::lround(static_cast<double>(image.cols) * height / image.rows));
    cv::resize(image, resized, cv::Size(width + width % 2, height));  // H.264 wants even sizes
    row.push_back(resized);
  }
  cv::Mat tiled;
  cv::hconcat(row, tiled);
  return tiled;
}

}  // namespace

Tracks DrawnTracks(const Tracks& tracks, const OverlayOptions& options) {
  return SelectPoints(tracks, DrawnIndices(tracks.num_points, options));
}

OverlaySummary RunOverlay(const Episode& episode, const Tracks& tracks, const OverlayOptions& options,
                          const std::string& out_folder, Progress* progress) {
  options.Check();
  const int T = episode.num_frames();
  if (tracks.num_frames != T) {
    throw InputError(episode.path, "frames", std::to_string(tracks.num_frames) + " frames (as the tracks)",
                     std::to_string(T));
  }
  const std::vector<int> cameras = DrawnCameras(episode, options);
  const std::vector<int> drawn = DrawnIndices(tracks.num_points, options);
  const int shown = static_cast<int>(drawn.size());
  std::vector<int> still_frames;
  for (int k = 0; k < options.num_stills; ++k) {
    still_frames.push_back(options.num_stills == 1 ? 0 : static_cast<int>(std::lround(k * (T - 1.0) / (options.num_stills - 1))));
  }
  CreateOutputFolders(out_folder);  // removed with what it holds if this run fails
  OverlaySummary summary;
  const VideoCodec codec = ChooseCodec(options, &summary.fallback);
  summary.codec = codec == VideoCodec::kH264 ? "h264" : "mjpeg";
  const std::string extension = VideoExtension(codec);
  std::vector<CameraDrawing> drawings;
  for (int c : cameras) {
    const RigCamera& camera = episode.rig.cameras[c];
    CameraDrawing d;
    d.camera = c;
    d.scale = options.scale > 0 ? options.scale : (camera.intrinsics.width < kAutoScaleBelowPx ? 2 : 1);
    for (size_t k = 0; k < tracks.camera_names.size(); ++k) {
      if (tracks.camera_names[k] == camera.name) d.camera_in_tracks = static_cast<int>(k);
    }
    d.video_path = (fs::path(out_folder) / (camera.name + extension)).string();
    for (int t : still_frames) {
      d.still_paths.push_back((fs::path(out_folder) / (camera.name + "_" + std::to_string(episode.frames[t]) + ".png")).string());
    }
    summary.files.push_back(d.video_path);
    summary.files.insert(summary.files.end(), d.still_paths.begin(), d.still_paths.end());
    d.stats_path = (fs::path(out_folder) / (camera.name + ".stats.json")).string();
    d.complete = fs::exists(d.video_path) && fs::exists(d.stats_path);
    for (const std::string& p : d.still_paths) d.complete = d.complete && fs::exists(p);
    drawings.push_back(std::move(d));
  }
  const std::string all_path = (fs::path(out_folder) / ("all" + extension)).string();
  const bool side_by_side = options.side_by_side && !fs::exists(all_path);
  if (options.side_by_side) summary.files.push_back(all_path);

  cv::Mat ramp(1, kPaletteLevels, CV_8UC1);
  for (int v = 0; v < kPaletteLevels; ++v) ramp.at<uint8_t>(0, v) = static_cast<uint8_t>(v);
  cv::Mat palette;
  cv::applyColorMap(ramp, palette, cv::COLORMAP_PLASMA);
  const TrackStyle style{drawn, options, palette};
  std::vector<std::unique_ptr<VideoOut>> videos(drawings.size());
  std::unique_ptr<VideoOut> all_video;
  for (CameraDrawing& d : drawings) {
    d.rows = options.trail_frames + 1;
    d.projections.assign(static_cast<size_t>(d.rows) * shown, Projection{});
  }
  ProgressStart(progress, "overlay", static_cast<int64_t>(drawings.size()) * T);
  for (int t = 0; t < T; ++t) {
    std::vector<cv::Mat> images;
    for (size_t k = 0; k < drawings.size(); ++k) {
      CameraDrawing& d = drawings[k];
      if (d.complete && !side_by_side) continue;
      const RigCamera& camera = episode.rig.cameras[d.camera];
      ProjectFrame(episode, tracks, camera, drawn, t, &d);
      ColorImage color = LoadFrameColor(episode, d.camera, t);
      cv::Mat rgb(color.height, color.width, CV_8UC3, color.rgb.data()), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      DrawnFrame frame;
      cv::resize(bgr, frame.image, cv::Size(camera.intrinsics.width * d.scale, camera.intrinsics.height * d.scale), 0,
                 0, d.scale > 1 ? cv::INTER_CUBIC : cv::INTER_LINEAR);
      cv::Mat& image = frame.image;
      auto visible = [&](int frame_index, int n) {
        return d.camera_in_tracks >= 0 ? tracks.is_visible_in(d.camera_in_tracks, frame_index, n)
                                       : tracks.is_visible(frame_index, n);
      };
      DrawTracks(d, t, style, visible, &frame);
      if (options.legend) DrawLegend(options, palette, d.scale, &image);
      d.visible_sum += frame.inside_count > 0 ? static_cast<double>(frame.visible_count) / frame.inside_count : 0;
      d.inside_sum += static_cast<double>(frame.inside_count) / std::max(1, shown);
      if (side_by_side) images.push_back(image);
      ProgressAdvance(progress);
      if (d.complete) continue;
      if (!videos[k]) videos[k] = std::make_unique<VideoOut>(d.video_path, codec, options, image.size());
      videos[k]->Write(image);
      for (size_t s = 0; s < still_frames.size(); ++s) {
        if (still_frames[s] != t || fs::exists(d.still_paths[s])) continue;
        std::vector<uint8_t> png;
        cv::imencode(".png", image, png);
        WriteFileAtomically(d.still_paths[s], std::string(png.begin(), png.end()));
        ++summary.files_written;
      }
    }
    if (side_by_side && !images.empty()) {
      const cv::Mat tiled = SideBySide(images);
      if (!all_video) all_video = std::make_unique<VideoOut>(all_path, codec, options, tiled.size());
      all_video->Write(tiled);
    }
  }
  for (size_t k = 0; k < drawings.size(); ++k) {
    const CameraDrawing& d = drawings[k];
    nlohmann::json stats;
    if (videos[k]) {
      stats = {{"visible_drawn_fraction", d.visible_sum / T}, {"inside_fraction", d.inside_sum / T}};
      WriteFileAtomically(d.stats_path, stats.dump() + "\n");  // before the video it describes
      videos[k]->Finish();
      ++summary.files_written;
    } else if (d.complete) {
      stats = nlohmann::json::parse(ReadFileToString(d.stats_path));
    } else {
      continue;
    }
    summary.cameras.push_back(episode.rig.cameras[d.camera].name);
    summary.visible_drawn_fraction.push_back(stats["visible_drawn_fraction"].get<double>());
    summary.inside_fraction.push_back(stats["inside_fraction"].get<double>());
  }
  if (all_video) {
    all_video->Finish();
    ++summary.files_written;
  }
  ProgressFinish(progress);
  return summary;
}

}  // namespace p4d

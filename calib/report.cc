#include "calib/report.h"

#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace p4d {

ColorImage DrawResiduals(const GreyImage& background, const CameraCalibration& camera, double magnification) {
  cv::Mat grey(background.height, background.width, CV_8UC1, const_cast<uint8_t*>(background.data.data()));
  cv::Mat canvas;
  cv::cvtColor(grey, canvas, cv::COLOR_GRAY2BGR);
  canvas = canvas * 0.6;  // dim the image so the marks stand out
  const int radius = std::max(2, background.width / 200);
  auto point = [](const Eigen::Vector2d& p) { return cv::Point2d(p.x(), p.y()); };
  for (const ViewResidual& view : camera.views) {
    for (size_t i = 0; i < view.detected_px.size(); ++i) {
      const Eigen::Vector2d& detected = view.detected_px[i];
      const Eigen::Vector2d tip = detected + magnification * (view.reprojected_px[i] - detected);
      const cv::Scalar colour = view.inlier[i] ? cv::Scalar(0, 220, 255) : cv::Scalar(255, 0, 255);
      cv::line(canvas, point(detected), point(tip), colour, 1, cv::LINE_AA);
      cv::circle(canvas, point(detected), radius, view.inlier[i] ? cv::Scalar(0, 200, 0) : cv::Scalar(255, 0, 255), 1,
                 cv::LINE_AA);
      cv::circle(canvas, point(view.reprojected_px[i]), 1, cv::Scalar(0, 0, 255), -1, cv::LINE_AA);
    }
  }
  char legend[256];
  std::snprintf(legend, sizeof(legend), "%s: RMS %.3f px over %d points in %d views, %d outliers; residuals x%g",
                camera.name.c_str(), camera.rms_px, camera.observations, camera.views_used, camera.outliers,
                magnification);
  const double font = std::max(0.4, background.width / 1600.0);
  cv::putText(canvas, legend, cv::Point(8, static_cast<int>(20 * font / 0.4)), cv::FONT_HERSHEY_SIMPLEX, font,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  cv::Mat rgb;
  cv::cvtColor(canvas, rgb, cv::COLOR_BGR2RGB);
  ColorImage image;
  image.width = rgb.cols;
  image.height = rgb.rows;
  image.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  return image;
}

}  // namespace p4d

#include "calib/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace p4d {
namespace {

const cv::Scalar kDetected(0, 200, 0);       // BGR green
const cv::Scalar kReprojected(40, 40, 255);  // red
const cv::Scalar kError(0, 220, 255);        // yellow
const cv::Scalar kOutlier(255, 0, 255);      // magenta
const cv::Scalar kText(255, 255, 255);
const cv::Scalar kPanel(30, 30, 30);
constexpr double kDim = 0.6;  // images are dimmed so that the marks stand out
constexpr int kHistogramWidth = 480, kHistogramHeight = 240, kHistogramBins = 40, kMargin = 30;
constexpr int kSummaryTextWidth = 420;
constexpr int kLineHeight = 22;

cv::Mat Dimmed(const GreyImage& image) {
  cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.data.data())), canvas;
  cv::cvtColor(grey, canvas, cv::COLOR_GRAY2BGR);
  return canvas * kDim;
}

ColorImage ToColorImage(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ColorImage image;
  image.width = rgb.cols;
  image.height = rgb.rows;
  image.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  return image;
}

cv::Mat ToMat(const ColorImage& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())), bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

double FontFor(int width) { return std::max(0.45, width / 1400.0); }

// Text lines in a dark box at the top-left.
void Legend(const std::vector<std::string>& lines, cv::Mat* canvas) {
  const double font = FontFor(canvas->cols);
  const int line = static_cast<int>(std::lround(kLineHeight * font / 0.45));
  int width = 0;
  for (const std::string& text : lines) {
    int baseline = 0;
    width = std::max(width, cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, font, 1, &baseline).width);
  }
  const cv::Rect box(0, 0, std::min(canvas->cols, width + 16), std::min(canvas->rows, line * static_cast<int>(lines.size()) + 8));
  cv::Mat roi = (*canvas)(box);
  cv::addWeighted(roi, 0.3, cv::Mat(roi.size(), roi.type(), kPanel), 0.7, 0, roi);
  for (size_t i = 0; i < lines.size(); ++i) {
    cv::putText(*canvas, lines[i], cv::Point(8, line * static_cast<int>(i + 1)), cv::FONT_HERSHEY_SIMPLEX, font, kText, 1,
                cv::LINE_AA);
  }
}

std::vector<double> InlierErrors(const CameraCalibration& camera) {
  std::vector<double> errors;
  for (const ViewResidual& view : camera.views) {
    for (size_t i = 0; i < view.detected_px.size(); ++i) {
      if (view.inlier[i]) errors.push_back((view.reprojected_px[i] - view.detected_px[i]).norm());
    }
  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

std::string Format(const char* format, double a, double b = 0, double c = 0) {
  char text[256];
  std::snprintf(text, sizeof(text), format, a, b, c);
  return text;
}

}  // namespace

ColorImage DrawViewResiduals(const GreyImage& image, const CameraCalibration& camera, const ViewResidual& view,
                             double magnification) {
  cv::Mat canvas = Dimmed(image);
  const int radius = std::max(3, image.width / 160);
  auto point = [](const Eigen::Vector2d& p) { return cv::Point2d(p.x(), p.y()); };
  for (size_t i = 0; i < view.detected_px.size(); ++i) {
    const Eigen::Vector2d& detected = view.detected_px[i];
    const Eigen::Vector2d tip = detected + magnification * (view.reprojected_px[i] - detected);
    cv::line(canvas, point(detected), point(tip), view.inlier[i] ? kError : kOutlier, 1, cv::LINE_AA);
    cv::circle(canvas, point(detected), radius, view.inlier[i] ? kDetected : kOutlier, 1, cv::LINE_AA);
  }
  for (const Eigen::Vector2d& p : view.reprojected_px) cv::circle(canvas, point(p), 2, kReprojected, cv::FILLED, cv::LINE_AA);
  int outliers = 0;
  for (bool inlier : view.inlier) outliers += !inlier;
  Legend({camera.name + ", frame " + std::to_string(view.frame) + Format(": RMS %.3f px over %.0f corners", view.rms_px,
                                                                         static_cast<double>(view.detected_px.size())),
          "green ring: detected corner   red dot: reprojected",
          Format("yellow: error x%g (magnified)   magenta: outlier (%.0f)", magnification, outliers)},
         &canvas);
  return ToColorImage(canvas);
}

std::vector<int> ReportViews(const CameraCalibration& camera, int count) {
  std::vector<int> chosen;
  const int n = static_cast<int>(camera.views.size());
  if (n == 0 || count <= 0) return chosen;
  int worst = 0;
  for (int v = 1; v < n; ++v) {
    if (camera.views[v].rms_px > camera.views[worst].rms_px) worst = v;
  }
  chosen.push_back(worst);
  for (int k = 0; static_cast<int>(chosen.size()) < std::min(count, n) && k < count; ++k) {
    const int v = static_cast<int>(std::lround(k * (n - 1.0) / std::max(1, count - 1)));
    if (std::find(chosen.begin(), chosen.end(), v) == chosen.end()) chosen.push_back(v);
  }
  return chosen;
}

ColorImage DrawErrorHistogram(const CameraCalibration& camera) {
  cv::Mat canvas(kHistogramHeight, kHistogramWidth, CV_8UC3, kPanel);
  const std::vector<double> errors = InlierErrors(camera);
  const double top = errors.empty() ? 1.0 : std::max(1e-3, errors[static_cast<size_t>(0.99 * (errors.size() - 1))] * 1.1);
  std::vector<int> bins(kHistogramBins, 0);
  for (double e : errors) ++bins[std::min(kHistogramBins - 1, static_cast<int>(e / top * kHistogramBins))];
  const int highest = std::max(1, *std::max_element(bins.begin(), bins.end()));
  const int plot_w = kHistogramWidth - 2 * kMargin, plot_h = kHistogramHeight - 2 * kMargin;
  for (int b = 0; b < kHistogramBins; ++b) {
    const int x0 = kMargin + b * plot_w / kHistogramBins, x1 = kMargin + (b + 1) * plot_w / kHistogramBins - 1;
    const int h = bins[b] * plot_h / highest;
    cv::rectangle(canvas, cv::Point(x0, kMargin + plot_h - h), cv::Point(x1, kMargin + plot_h), cv::Scalar(200, 160, 90),
                  cv::FILLED);
  }
  cv::line(canvas, cv::Point(kMargin, kMargin + plot_h), cv::Point(kMargin + plot_w, kMargin + plot_h), kText, 1);
  auto mark = [&](double value, const cv::Scalar& colour, const std::string& name) {
    const int x = kMargin + static_cast<int>(std::min(1.0, value / top) * plot_w);
    cv::line(canvas, cv::Point(x, kMargin), cv::Point(x, kMargin + plot_h), colour, 1, cv::LINE_AA);
    cv::putText(canvas, name, cv::Point(x + 3, kMargin + 12), cv::FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv::LINE_AA);
  };
  if (!errors.empty()) {
    mark(errors[errors.size() / 2], kDetected, "median");
    mark(camera.rms_px, kError, "RMS");
    mark(errors[static_cast<size_t>(0.95 * (errors.size() - 1))], kReprojected, "p95");
  }
  cv::putText(canvas, camera.name + Format(": reprojection error of %.0f corners (px)", static_cast<double>(errors.size())),
              cv::Point(kMargin, 20), cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1, cv::LINE_AA);
  cv::putText(canvas, "0", cv::Point(kMargin - 4, kHistogramHeight - 10), cv::FONT_HERSHEY_SIMPLEX, 0.4, kText, 1);
  cv::putText(canvas, Format("%.2f px", top), cv::Point(kMargin + plot_w - 50, kHistogramHeight - 10),
              cv::FONT_HERSHEY_SIMPLEX, 0.4, kText, 1, cv::LINE_AA);
  return ToColorImage(canvas);
}

Coverage DrawCoverage(const GreyImage& background, const CameraCalibration& camera) {
  cv::Mat canvas = Dimmed(background);
  std::vector<bool> covered(kCoverageColumns * kCoverageRows, false);
  for (const ViewResidual& view : camera.views) {
    for (size_t i = 0; i < view.detected_px.size(); ++i) {
      if (!view.inlier[i]) continue;
      const Eigen::Vector2d& p = view.detected_px[i];
      const int cx = std::clamp(static_cast<int>(p.x() * kCoverageColumns / background.width), 0, kCoverageColumns - 1);
      const int cy = std::clamp(static_cast<int>(p.y() * kCoverageRows / background.height), 0, kCoverageRows - 1);
      covered[cy * kCoverageColumns + cx] = true;
    }
  }
  cv::Mat overlay = canvas.clone();
  for (int cy = 0; cy < kCoverageRows; ++cy) {
    for (int cx = 0; cx < kCoverageColumns; ++cx) {
      const cv::Rect cell(cx * background.width / kCoverageColumns, cy * background.height / kCoverageRows,
                          background.width / kCoverageColumns, background.height / kCoverageRows);
      if (covered[cy * kCoverageColumns + cx]) cv::rectangle(overlay, cell, kDetected, cv::FILLED);
      cv::rectangle(canvas, cell, cv::Scalar(90, 90, 90), 1);
    }
  }
  cv::addWeighted(overlay, 0.35, canvas, 0.65, 0, canvas);
  for (const ViewResidual& view : camera.views) {
    for (const Eigen::Vector2d& p : view.detected_px) cv::circle(canvas, cv::Point2d(p.x(), p.y()), 1, kError, cv::FILLED);
  }
  Coverage coverage;
  coverage.fraction = static_cast<double>(std::count(covered.begin(), covered.end(), true)) / covered.size();
  Legend({camera.name + Format(": corners of %.0f views; %.0f %% of the image's cells covered",
                               static_cast<double>(camera.views.size()), 100 * coverage.fraction),
          Format("green: a %.0f x %.0f cell with a detected corner   yellow: corners", kCoverageColumns, kCoverageRows)},
         &canvas);
  coverage.image = ToColorImage(canvas);
  return coverage;
}

ColorImage DrawSummaryPage(const std::string& title, const std::vector<SummaryRow>& rows) {
  std::vector<cv::Mat> bands;
  for (const SummaryRow& row : rows) {
    std::vector<cv::Mat> cells;
    cv::Mat text(kHistogramHeight, kSummaryTextWidth, CV_8UC3, kPanel);
    for (size_t i = 0; i < row.lines.size(); ++i) {
      cv::putText(text, row.lines[i], cv::Point(10, kLineHeight * static_cast<int>(i + 1)), cv::FONT_HERSHEY_SIMPLEX,
                  i == 0 ? 0.6 : 0.45, kText, 1, cv::LINE_AA);
    }
    cells.push_back(text);
    for (const ColorImage* picture : {&row.coverage, &row.worst_view, &row.histogram}) {
      if (picture->width == 0) continue;
      cv::Mat scaled;
      const cv::Mat bgr = ToMat(*picture);
      cv::resize(bgr, scaled, cv::Size(bgr.cols * kHistogramHeight / bgr.rows, kHistogramHeight), 0, 0, cv::INTER_AREA);
      cells.push_back(scaled);
    }
    cv::Mat band;
    cv::hconcat(cells, band);
    bands.push_back(band);
  }
  int width = 800;
  for (const cv::Mat& band : bands) width = std::max(width, band.cols);
  cv::Mat page(kLineHeight * 2, width, CV_8UC3, kPanel);
  cv::putText(page, title, cv::Point(10, kLineHeight + 6), cv::FONT_HERSHEY_SIMPLEX, 0.7, kText, 1, cv::LINE_AA);
  for (cv::Mat& band : bands) {
    cv::Mat padded(band.rows, width, CV_8UC3, kPanel);
    band.copyTo(padded(cv::Rect(0, 0, band.cols, band.rows)));
    cv::vconcat(page, padded, page);
  }
  return ToColorImage(page);
}

}  // namespace p4d

// Test helper for the viewer's browser test: the share of pixels of A.png that differ from the page background
// (#15171c) by more than kBackgroundTolerance in some channel, and with B.png the mean absolute difference per
// channel (0-255) and the share of pixels differing by more than kPixelTolerance.
// Usage: image_compare A.png [B.png]  (prints "foreground F" and "mean_abs_diff D changed C")
#include <cstdio>
#include <cstdlib>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace {
constexpr int kBackgroundTolerance = 30;
constexpr int kPixelTolerance = 40;
const cv::Vec3b kBackgroundBgr(0x1c, 0x17, 0x15);
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fputs("usage: image_compare A.png [B.png]\n", stderr);
    return 2;
  }
  const cv::Mat a = cv::imread(argv[1], cv::IMREAD_COLOR);
  if (a.empty()) {
    std::fprintf(stderr, "%s: image: expected a readable PNG, found none\n", argv[1]);
    return 2;
  }
  int64_t foreground = 0;
  for (int v = 0; v < a.rows; ++v) {
    for (int u = 0; u < a.cols; ++u) {
      const cv::Vec3b p = a.at<cv::Vec3b>(v, u);
      bool differs = false;
      for (int k = 0; k < 3; ++k) differs = differs || std::abs(p[k] - kBackgroundBgr[k]) > kBackgroundTolerance;
      foreground += differs;
    }
  }
  std::printf("foreground %.6f\n", static_cast<double>(foreground) / (static_cast<double>(a.rows) * a.cols));
  if (argc < 3) return 0;
  const cv::Mat b = cv::imread(argv[2], cv::IMREAD_COLOR);
  if (b.empty() || b.size() != a.size()) {
    std::fprintf(stderr, "%s: image: expected a PNG of %dx%d, found another\n", argv[2], a.cols, a.rows);
    return 2;
  }
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  int64_t changed = 0;
  for (int v = 0; v < diff.rows; ++v) {
    for (int u = 0; u < diff.cols; ++u) {
      const cv::Vec3b d = diff.at<cv::Vec3b>(v, u);
      changed += d[0] > kPixelTolerance || d[1] > kPixelTolerance || d[2] > kPixelTolerance;
    }
  }
  const cv::Scalar mean = cv::mean(diff);
  std::printf("mean_abs_diff %.4f changed %.6f\n", (mean[0] + mean[1] + mean[2]) / 3,
              static_cast<double>(changed) / (static_cast<double>(diff.rows) * diff.cols));
  return 0;
}

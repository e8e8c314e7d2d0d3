#include "geometry/image.h"

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <set>

#include <jpeglib.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace p4d {
namespace {

std::string DescribeMat(const cv::Mat& image) {
  const int depth = image.depth();
  const char* bits = depth == CV_8U ? "8-bit" : depth == CV_16U ? "16-bit" : depth == CV_32F ? "32-bit float"
                                                                                             : "other-depth";
  return std::string(bits) + " " + std::to_string(image.channels()) + "-channel " + std::to_string(image.cols) +
         "x" + std::to_string(image.rows);
}

// Images larger than this are refused before decoding (OpenCV's own limit is 2^30 pixels and would abort).
constexpr int64_t kMaxImagePixels = int64_t{1} << 28;
constexpr size_t kPngHeaderBytes = 24;     // signature (8) + IHDR length and type (8) + width and height (8)
constexpr size_t kJpegEndSearchBytes = 4096;  // a JPEG's end marker is accepted this close to the file's end

uint32_t BigEndian32(const std::string& bytes, size_t at) {
  uint32_t value = 0;
  for (size_t i = 0; i < 4; ++i) value = (value << 8) | static_cast<uint8_t>(bytes[at + i]);
  return value;
}

// The width and height a JPEG's frame header (SOF0..SOF15 but DHT, JPG, DAC) declares; false when none is found
// in the marker segments before the scan.
bool JpegSize(const std::string& bytes, uint64_t* width, uint64_t* height) {
  size_t at = 2;  // after SOI
  while (at + 4 <= bytes.size() && static_cast<uint8_t>(bytes[at]) == 0xFF) {
    const uint8_t marker = static_cast<uint8_t>(bytes[at + 1]);
    const size_t length = (static_cast<uint8_t>(bytes[at + 2]) << 8) | static_cast<uint8_t>(bytes[at + 3]);
    const bool frame_header = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (frame_header && at + 9 <= bytes.size()) {
      *height = (static_cast<uint8_t>(bytes[at + 5]) << 8) | static_cast<uint8_t>(bytes[at + 6]);
      *width = (static_cast<uint8_t>(bytes[at + 7]) << 8) | static_cast<uint8_t>(bytes[at + 8]);
      return true;
    }
    if (marker == 0xDA || length < 2) return false;  // start of scan, or a malformed segment
    at += 2 + length;
  }
  return false;
}

// The JPEG files decoded with libjpeg warnings, process-wide.
struct CorruptJpegRecord {
  std::mutex mutex;
  std::set<std::string> paths;
  std::string first;
};

CorruptJpegRecord& CorruptJpegs() {
  static CorruptJpegRecord record;
  return record;
}

// libjpeg's error manager for one decode: an error jumps back to DecodeJpeg with its message; warnings (corrupt data
// libjpeg repairs) are counted, the first kept, never printed (libjpeg's default prints them on stderr).
struct JpegErrors {
  jpeg_error_mgr manager;  // first: libjpeg hands back a pointer to it
  std::jmp_buf jump;
  int warnings = 0;
  char first_warning[JMSG_LENGTH_MAX] = {};
  char error[JMSG_LENGTH_MAX] = {};
};

void JpegErrorExit(j_common_ptr info) {
  JpegErrors* errors = reinterpret_cast<JpegErrors*>(info->err);
  (*info->err->format_message)(info, errors->error);
  std::longjmp(errors->jump, 1);
}

void JpegMessage(j_common_ptr info, int level) {
  constexpr int kWarningLevel = -1;  // libjpeg's levels: -1 warning, 0 and up trace messages
  if (level != kWarningLevel) return;
  JpegErrors* errors = reinterpret_cast<JpegErrors*>(info->err);
  if (errors->warnings++ == 0) (*info->err->format_message)(info, errors->first_warning);
}

struct JpegPixels {
  int width = 0, height = 0, channels = 0;
  bool cmyk = false;           // four components (Adobe CMYK / YCCK), converted afterwards
  std::vector<uint8_t> data;   // row-major, width * height * (cmyk ? 4 : channels)
};

// Every libjpeg call of a decode. An error longjmps out of this frame, which therefore holds nothing with a
// destructor. Output as OpenCV's imdecode: BGR for colour, the luma channel for grey; OpenCV's CMYK conversion.
void ReadJpeg(jpeg_decompress_struct* info, bool grey, JpegPixels* out) {
  jpeg_read_header(info, TRUE);
  out->cmyk = info->num_components == 4;
  out->channels = grey || info->num_components == 1 ? 1 : 3;
  info->out_color_space = out->cmyk ? JCS_CMYK : out->channels == 3 ? JCS_EXT_BGR : JCS_GRAYSCALE;
  jpeg_start_decompress(info);
  out->width = static_cast<int>(info->output_width);
  out->height = static_cast<int>(info->output_height);
  const size_t row_bytes = static_cast<size_t>(info->output_width) * info->output_components;
  out->data.resize(row_bytes * info->output_height);
  while (info->output_scanline < info->output_height) {
    JSAMPROW row = out->data.data() + row_bytes * info->output_scanline;
    jpeg_read_scanlines(info, &row, 1);
  }
  jpeg_finish_decompress(info);
}

// OpenCV's CMYK (as libjpeg returns Adobe files) to BGR or grey (icvCvt_CMYK2BGR / CMYK2Gray).
cv::Mat FromCmyk(const JpegPixels& pixels) {
  constexpr int kShift = 14;
  constexpr int kRed = static_cast<int>(0.299 * (1 << kShift) + 0.5);
  constexpr int kGreen = static_cast<int>(0.587 * (1 << kShift) + 0.5);
  constexpr int kBlue = (1 << kShift) - kRed - kGreen;
  cv::Mat image(pixels.height, pixels.width, pixels.channels == 1 ? CV_8UC1 : CV_8UC3);
  const size_t count = static_cast<size_t>(pixels.width) * pixels.height;
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* cmyk = &pixels.data[4 * i];
    const int k = cmyk[3];
    const int c = k - ((255 - cmyk[0]) * k >> 8), m = k - ((255 - cmyk[1]) * k >> 8);
    const int y = k - ((255 - cmyk[2]) * k >> 8);
    if (pixels.channels == 1) {
      image.data[i] = static_cast<uint8_t>((y * kBlue + m * kGreen + c * kRed + (1 << (kShift - 1))) >> kShift);
    } else {
      image.data[3 * i] = static_cast<uint8_t>(y), image.data[3 * i + 1] = static_cast<uint8_t>(m);
      image.data[3 * i + 2] = static_cast<uint8_t>(c);
    }
  }
  return image;
}

// Decodes a JPEG with libjpeg directly (OpenCV's decoder leaves libjpeg's warnings on stderr). Corrupt data that
// libjpeg repairs is decoded as it repairs it and recorded (CorruptJpegFrames); data it cannot decode is an
// InputError. EXIF orientation is not applied (as OpenCV's IMREAD_UNCHANGED): pixels stay on the sensor's grid.
cv::Mat DecodeJpeg(const std::string& path, const std::string& bytes, bool grey) {
  jpeg_decompress_struct info;
  const std::unique_ptr<JpegErrors> errors = std::make_unique<JpegErrors>();
  const std::unique_ptr<JpegPixels> pixels = std::make_unique<JpegPixels>();  // not changed here after setjmp
  info.err = jpeg_std_error(&errors->manager);
  errors->manager.error_exit = JpegErrorExit;
  errors->manager.emit_message = JpegMessage;
  jpeg_create_decompress(&info);
  if (setjmp(errors->jump) != 0) {
    jpeg_destroy_decompress(&info);
    throw InputError(path, "image", "a decodable PNG or JPEG", std::string("a corrupt JPEG (") + errors->error + ")");
  }
  jpeg_mem_src(&info, reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<unsigned long>(bytes.size()));
  ReadJpeg(&info, grey, pixels.get());
  jpeg_destroy_decompress(&info);
  if (errors->warnings > 0) {
    CorruptJpegRecord& record = CorruptJpegs();
    const std::lock_guard<std::mutex> lock(record.mutex);
    if (record.paths.insert(path).second && record.first.empty()) record.first = path + ": " + errors->first_warning;
  }
  if (pixels->cmyk) return FromCmyk(*pixels);
  return cv::Mat(pixels->height, pixels->width, pixels->channels == 1 ? CV_8UC1 : CV_8UC3, pixels->data.data())
      .clone();
}

cv::Mat Decode(const std::string& path, int flags = cv::IMREAD_UNCHANGED) {
  if (!std::filesystem::is_regular_file(path)) {
    throw InputError(path, "image", "an existing image file", "no such file");
  }
  // imdecode from our own buffer rather than imread, so an unreadable file and a corrupt one are told apart.
  const std::string bytes = ReadFileToString(path);
  if (bytes.empty()) throw InputError(path, "image", "a PNG or JPEG file", "an empty file (0 bytes)");
  if (bytes.size() > static_cast<size_t>(std::numeric_limits<int>::max())) {
    throw InputError(path, "image", "a file of less than 2 GiB", std::to_string(bytes.size()) + " bytes");
  }
  // A complete PNG ends with its IEND chunk and a complete JPEG with the EOI marker (trailing bytes after it are
  // tolerated, as decoders do). Checking first gives the user a clear answer and keeps libpng / libjpeg from
  // printing their own warnings for a truncated file.
  static const std::string kPngSignature("\x89PNG\r\n\x1a\n", 8), kPngEnd("IEND\xae\x42\x60\x82", 8);
  static const std::string kJpegEnd("\xff\xd9", 2);
  const bool png = bytes.compare(0, 8, kPngSignature) == 0;
  const bool jpeg = bytes.size() >= 2 && static_cast<uint8_t>(bytes[0]) == 0xFF && static_cast<uint8_t>(bytes[1]) == 0xD8;
  const size_t jpeg_end = jpeg ? bytes.rfind(kJpegEnd) : std::string::npos;
  const bool complete = png ? bytes.size() >= 20 && bytes.compare(bytes.size() - 8, 8, kPngEnd) == 0
                            : jpeg ? jpeg_end != std::string::npos && jpeg_end > 2 &&
                                         bytes.size() - jpeg_end <= kJpegEndSearchBytes
                                   : true;
  if (!complete) {
    throw InputError(path, "image", "a decodable PNG or JPEG",
                     "a truncated file (" + std::to_string(bytes.size()) + " bytes, no end marker)");
  }
  if (!png && !jpeg) {
    // OpenCV would try its other decoders (TIFF, EXR, ...) on anything else; episodes hold PNG and JPEG only.
    throw InputError(path, "image", "a PNG or JPEG file", "another format (no PNG or JPEG signature)");
  }
  uint64_t width = 0, height = 0;
  const bool sized = png ? bytes.size() >= kPngHeaderBytes : JpegSize(bytes, &width, &height);
  if (png && sized) width = BigEndian32(bytes, 16), height = BigEndian32(bytes, 20);
  if (sized) {
    // Each side is below 2^32 (PNG) or 2^16 (JPEG): the product fits 64 unsigned bits.
    if (width * height > static_cast<uint64_t>(kMaxImagePixels)) {
      throw InputError(path, "image size", "at most " + std::to_string(kMaxImagePixels) + " pixels",
                       std::to_string(width) + "x" + std::to_string(height) + " in its header");
    }
  }
  if (jpeg) return DecodeJpeg(path, bytes, flags == cv::IMREAD_GRAYSCALE);
  cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  cv::Mat image;
  try {
    image = cv::imdecode(buffer, flags);
  } catch (const cv::Exception& error) {
    throw InputError(path, "image", "a decodable PNG or JPEG", "a file OpenCV refuses (" + error.err + ")");
  }
  if (image.empty()) {
    throw InputError(path, "image", "a decodable PNG or JPEG",
                     "a truncated or corrupt file (" + std::to_string(bytes.size()) + " bytes)");
  }
  return image;
}

// Copies a continuous or strided single-type image into a row-major vector.
template <typename T>
std::vector<T> CopyPixels(const cv::Mat& image) {
  const size_t row_values = static_cast<size_t>(image.cols) * image.channels();
  std::vector<T> data(row_values * image.rows);
  for (int v = 0; v < image.rows; ++v) {
    std::memcpy(data.data() + v * row_values, image.ptr<T>(v), row_values * sizeof(T));
  }
  return data;
}

// How rows are filtered before zlib: libpng's adaptive choice among its five filters per row (what OpenCV asks for
// whenever a level is given), or the "sub" filter on every row with zlib's run-length strategy (what OpenCV does
// when no level is given; level 1). The second suits label images — long runs of one value: a 640x480 mask of the
// board sample encodes in 0.4 ms against 1.6, in a file of about the same size (1.9 kB against 2.3) — but not camera
// frames (+70 % bytes on a rendered RGB frame).
enum class PngRows { kAdaptive, kRuns };

void Save(const cv::Mat& image, const std::string& path, int compression, PngRows rows = PngRows::kAdaptive) {
  P4D_CHECK(compression >= kPngCompressionStored && compression <= kPngCompressionSmallest,
            "PNG compression level out of range");
  std::vector<uchar> bytes;
  std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, compression};
  if (rows == PngRows::kRuns && compression == kPngCompressionFast) params.clear();  // OpenCV's own fast path
  if (!cv::imencode(".png", image, bytes, params)) {
    throw InputError(path, "image", "an encodable image", DescribeMat(image));
  }
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace

DepthImage LoadDepthImage(const std::string& path) {
  cv::Mat image = Decode(path);
  if (image.depth() != CV_16U || image.channels() != 1) {
    throw InputError(path, "depth image", "16-bit single-channel PNG", DescribeMat(image));
  }
  DepthImage depth;
  depth.width = image.cols;
  depth.height = image.rows;
  depth.data = CopyPixels<uint16_t>(image);
  return depth;
}

ColorImage LoadColorImage(const std::string& path) {
  cv::Mat image = Decode(path);
  if (image.depth() != CV_8U) throw InputError(path, "colour image", "8-bit grey, RGB or RGBA", DescribeMat(image));
  cv::Mat rgb;
  switch (image.channels()) {
    case 1: cv::cvtColor(image, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(image, rgb, cv::COLOR_BGRA2RGB); break;
    default: throw InputError(path, "colour image", "1, 3 or 4 channels", DescribeMat(image));
  }
  ColorImage color;
  color.width = rgb.cols;
  color.height = rgb.rows;
  color.rgb = CopyPixels<uint8_t>(rgb);
  return color;
}

GreyImage LoadGreyImage(const std::string& path) {
  // JPEG: libjpeg decodes the luma channel directly (no chroma upsampling and colour round trip), which is what
  // detectors should see; PNG: OpenCV's luma of the colour image.
  cv::Mat image = Decode(path, cv::IMREAD_GRAYSCALE);
  if (image.depth() != CV_8U || image.channels() != 1) {
    throw InputError(path, "image", "an 8-bit image", DescribeMat(image));
  }
  GreyImage grey;
  grey.width = image.cols;
  grey.height = image.rows;
  grey.data = CopyPixels<uint8_t>(image);
  return grey;
}

LabelImage LoadLabelImage(const std::string& path) {
  cv::Mat image = Decode(path);
  if (image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U)) {
    throw InputError(path, "mask image", "8- or 16-bit single-channel PNG", DescribeMat(image));
  }
  cv::Mat labels;
  image.convertTo(labels, CV_16U);
  LabelImage result;
  result.width = labels.cols;
  result.height = labels.rows;
  result.data = CopyPixels<uint16_t>(labels);
  return result;
}

void PngOptions::Check() const { CheckFields(*this, "PngOptions"); }

CorruptJpegFrames CorruptJpegFramesDecoded() {
  CorruptJpegRecord& record = CorruptJpegs();
  const std::lock_guard<std::mutex> lock(record.mutex);
  return {static_cast<int64_t>(record.paths.size()), record.first};
}

void SaveDepthPng(const DepthImage& image, const std::string& path, int compression) {
  Save(cv::Mat(image.height, image.width, CV_16UC1, const_cast<uint16_t*>(image.data.data())), path, compression);
}

void SaveColorPng(const ColorImage& image, const std::string& path, int compression) {
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())), bgr,
               cv::COLOR_RGB2BGR);
  Save(bgr, path, compression);
}

void SaveColorJpeg(const ColorImage& image, const std::string& path, int quality) {
  P4D_CHECK(quality >= 1 && quality <= 100, "JPEG quality out of range");
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())), bgr,
               cv::COLOR_RGB2BGR);
  std::vector<uchar> bytes;
  if (!cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw InputError(path, "image", "an encodable image", DescribeMat(bgr));
  }
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

void SaveLabelPng(const LabelImage& image, const std::string& path, int compression) {
  const cv::Mat labels(image.height, image.width, CV_16UC1, const_cast<uint16_t*>(image.data.data()));
  double max_label = 0;
  if (!image.data.empty()) cv::minMaxLoc(labels, nullptr, &max_label);
  if (max_label < 256) {  // 8-bit when the labels fit: smaller files, and what most mask tools write
    cv::Mat labels8;
    labels.convertTo(labels8, CV_8U);
    Save(labels8, path, compression, PngRows::kRuns);
  } else {
    Save(labels, path, compression, PngRows::kRuns);
  }
}

}  // namespace p4d

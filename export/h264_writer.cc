#include "export/h264_writer.h"

#include <cstring>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
}

#include "core/error.h"

namespace p4d {
namespace {

constexpr int kFrameRateDenominatorMax = 1000;  // the frame rate as a fraction with at most this denominator

std::string AvError(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, text, sizeof(text));
  return text;
}

void SilenceFfmpeg() { av_log_set_level(AV_LOG_QUIET); }

}  // namespace

struct H264Writer::Impl {
  std::string path;
  int width = 0, height = 0;  // of the frames given
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  int64_t next_pts = 0;
  cv::Mat padded, yuv;

  ~Impl() {
    if (format != nullptr && format->pb != nullptr) avio_closep(&format->pb);
    avformat_free_context(format);
    avcodec_free_context(&codec);
    av_frame_free(&frame);
    av_packet_free(&packet);
  }

  [[noreturn]] void Fail(const std::string& what, int code) const {
    throw InputError(path, "file", "a writable H.264 video", what + " (" + AvError(code) + ")");
  }

  // Sends `input` (null: flush) and writes every packet the encoder hands back.
  void Encode(const AVFrame* input) {
    int status = avcodec_send_frame(codec, input);
    if (status < 0) Fail("cannot encode", status);
    while ((status = avcodec_receive_packet(codec, packet)) >= 0) {
      if (packet->duration == 0) packet->duration = 1;  // one frame, in the codec's time base
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      status = av_interleaved_write_frame(format, packet);  // takes the packet's data
      if (status < 0) Fail("cannot write", status);
    }
    if (status != AVERROR(EAGAIN) && status != AVERROR_EOF) Fail("cannot encode", status);
  }
};

bool H264Available() {
  SilenceFfmpeg();
  return avcodec_find_encoder_by_name("libx264") != nullptr;
}

H264Writer::H264Writer(const std::string& path, double fps, int width, int height, const std::string& preset,
                       int crf)
    : impl_(std::make_unique<Impl>()) {
  SilenceFfmpeg();
  Impl& w = *impl_;
  w.path = path;
  w.width = width;
  w.height = height;
  const AVCodec* encoder = avcodec_find_encoder_by_name("libx264");
  if (encoder == nullptr) throw InputError(path, "file", "a writable H.264 video", "FFmpeg without libx264");
  int status = avformat_alloc_output_context2(&w.format, nullptr, "mp4", path.c_str());
  if (status < 0) w.Fail("no MP4 muxer", status);
  w.stream = avformat_new_stream(w.format, nullptr);
  w.codec = avcodec_alloc_context3(encoder);
  w.frame = av_frame_alloc();
  w.packet = av_packet_alloc();
  if (w.stream == nullptr || w.codec == nullptr || w.frame == nullptr || w.packet == nullptr) {
    w.Fail("out of memory", AVERROR(ENOMEM));
  }
  w.codec->width = width + width % 2;  // 4:2:0 needs even sizes
  w.codec->height = height + height % 2;
  w.codec->pix_fmt = AV_PIX_FMT_YUV420P;
  w.codec->framerate = av_d2q(fps, kFrameRateDenominatorMax);
  w.codec->time_base = av_inv_q(w.codec->framerate);
  w.codec->thread_count = 1;
  w.codec->max_b_frames = 0;  // decode order = display order: no edit list, which players then trim
  if (w.format->oformat->flags & AVFMT_GLOBALHEADER) w.codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  AVDictionary* options = nullptr;
  av_dict_set(&options, "preset", preset.c_str(), 0);
  av_dict_set(&options, "crf", std::to_string(crf).c_str(), 0);
  status = avcodec_open2(w.codec, encoder, &options);
  av_dict_free(&options);
  if (status < 0) w.Fail("cannot open libx264 with preset " + preset, status);
  status = avcodec_parameters_from_context(w.stream->codecpar, w.codec);
  if (status < 0) w.Fail("cannot configure the stream", status);
  w.stream->time_base = w.codec->time_base;
  w.stream->avg_frame_rate = w.codec->framerate;
  status = avio_open(&w.format->pb, path.c_str(), AVIO_FLAG_WRITE);
  if (status < 0) w.Fail("cannot open", status);
  status = avformat_write_header(w.format, nullptr);
  if (status < 0) w.Fail("cannot write the header", status);
  w.frame->format = w.codec->pix_fmt;
  w.frame->width = w.codec->width;
  w.frame->height = w.codec->height;
  status = av_frame_get_buffer(w.frame, 0);
  if (status < 0) w.Fail("out of memory", status);
}

H264Writer::~H264Writer() = default;

void H264Writer::Write(const uint8_t* bgr, size_t step) {
  Impl& w = *impl_;
  const cv::Mat image(w.height, w.width, CV_8UC3, const_cast<uint8_t*>(bgr), step);
  const int pad_right = w.codec->width - w.width, pad_bottom = w.codec->height - w.height;
  const cv::Mat* even = &image;  // the image at even width and height (4:2:0): padded only when it is odd
  if (pad_right > 0 || pad_bottom > 0) {
    cv::copyMakeBorder(image, w.padded, 0, pad_bottom, 0, pad_right, cv::BORDER_REPLICATE);
    even = &w.padded;
  }
  cv::cvtColor(*even, w.yuv, cv::COLOR_BGR2YUV_I420);  // Y, then U and V at half size, contiguous
  const int status = av_frame_make_writable(w.frame);
  if (status < 0) w.Fail("out of memory", status);
  const int plane_width[3] = {w.codec->width, w.codec->width / 2, w.codec->width / 2};
  const int plane_height[3] = {w.codec->height, w.codec->height / 2, w.codec->height / 2};
  const uint8_t* source = w.yuv.data;
  for (int p = 0; p < 3; ++p) {
    for (int row = 0; row < plane_height[p]; ++row) {
      std::memcpy(w.frame->data[p] + static_cast<size_t>(row) * w.frame->linesize[p], source, plane_width[p]);
      source += plane_width[p];
    }
  }
  w.frame->pts = w.next_pts++;
  w.Encode(w.frame);
}

void H264Writer::Finish() {
  Impl& w = *impl_;
  w.Encode(nullptr);
  const int status = av_write_trailer(w.format);
  if (status < 0) w.Fail("cannot write the index", status);
  avio_closep(&w.format->pb);
}

}  // namespace p4d

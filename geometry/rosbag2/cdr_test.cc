// CDR decoding of the ROS 2 message types P4D reads: hand-made bytes in both byte orders, alignment after the
// encapsulation header, and messages cut short.
#include "geometry/rosbag2/cdr.h"

#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"

namespace p4d::rosbag2 {
namespace {

const uint8_t* Data(const std::string& bytes) { return reinterpret_cast<const uint8_t*>(bytes.data()); }

TEST(Cdr, ImageLittleEndianBytesAsTheSpecLaysThemOut) {
  rosmsg::Image image;
  image.header.stamp_ns = 1700000000LL * 1000000000 + 33333333;
  image.header.frame_id = "cam";  // 4 bytes with the NUL: the next uint32 needs no padding
  image.height = 2;
  image.width = 3;
  image.encoding = "rgb8";
  image.step = 9;
  image.data = std::vector<uint8_t>(18, 7);
  const std::string bytes = EncodeImage(image);
  // header 4 + sec 4 + nanosec 4 + (4 + 4) frame_id + 4 + 4 + (4 + 5) encoding + 1 is_bigendian (ending at 34
  // after the header), 2 bytes of padding to 36, step 4, data count 4, 18 bytes.
  ASSERT_EQ(bytes.size(), 4u + 4 + 4 + 8 + 4 + 4 + 9 + 1 + 2 + 4 + 4 + 18);
  EXPECT_EQ(bytes.substr(0, 4), std::string("\x00\x01\x00\x00", 4));
  EXPECT_EQ(static_cast<uint8_t>(bytes[4]), 0x00);  // 1700000000 = 0x6553F100, little-endian
  EXPECT_EQ(static_cast<uint8_t>(bytes[5]), 0xF1);
  EXPECT_EQ(static_cast<uint8_t>(bytes[7]), 0x65);
  const rosmsg::Image back = DecodeImage(Data(bytes), bytes.size(), "f: /t");
  EXPECT_EQ(back.header.stamp_ns, image.header.stamp_ns);
  EXPECT_EQ(back.header.frame_id, "cam");
  EXPECT_EQ(back.height, 2u);
  EXPECT_EQ(back.width, 3u);
  EXPECT_EQ(back.encoding, "rgb8");
  EXPECT_FALSE(back.is_bigendian);
  EXPECT_EQ(back.step, 9u);
  EXPECT_EQ(back.data, image.data);
  EXPECT_EQ(DecodeHeaderStamp(Data(bytes), bytes.size(), "f: /t"), image.header.stamp_ns);
}

TEST(Cdr, BigEndianCameraInfoWithDoublesAlignedToEight) {
  rosmsg::CameraInfo info;
  info.header.stamp_ns = 5 * 1000000000LL + 7;
  info.header.frame_id = "color_optical";  // 14 bytes with NUL
  info.width = 640;
  info.height = 480;
  info.distortion_model = "plumb_bob";
  info.d = {0.1, -0.2, 0.001, 0.002, 0.05};
  info.k = {615.5, 0, 320.25, 0, 616.75, 240.5, 0, 0, 1};
  const std::string bytes = EncodeCameraInfo(info, /*big_endian=*/true);
  EXPECT_EQ(bytes.substr(0, 4), std::string("\x00\x00\x00\x00", 4));
  // After the frame_id (ending at 8 + 4 + 14 = 26 after the header) height at 28, width at 32: 640 big-endian.
  EXPECT_EQ(bytes.substr(4 + 32, 4), std::string("\x00\x00\x02\x80", 4));
  const rosmsg::CameraInfo back = DecodeCameraInfo(Data(bytes), bytes.size(), "f: /info");
  EXPECT_EQ(back.header.stamp_ns, info.header.stamp_ns);
  EXPECT_EQ(back.header.frame_id, "color_optical");
  EXPECT_EQ(back.width, 640u);
  EXPECT_EQ(back.height, 480u);
  EXPECT_EQ(back.distortion_model, "plumb_bob");
  EXPECT_EQ(back.d, info.d);
  EXPECT_EQ(back.k, info.k);
  // The same message little-endian decodes to the same values.
  const std::string little = EncodeCameraInfo(info);
  EXPECT_EQ(DecodeCameraInfo(Data(little), little.size(), "f: /info").k, info.k);
  EXPECT_EQ(little.size(), bytes.size());
}

TEST(Cdr, TfMessageAndJointStateByHand) {
  CdrWriter w;
  w.U32(1);  // one transform
  w.Header({2000000003, "world"});
  w.String("cam_color_optical_frame");
  for (double v : {0.5, -0.25, 1.0, 0.0, 0.0, 0.70710678118654757, 0.70710678118654757}) w.F64(v);
  const rosmsg::TfMessage tf = DecodeTfMessage(Data(w.bytes()), w.bytes().size(), "f: /tf_static");
  ASSERT_EQ(tf.transforms.size(), 1u);
  EXPECT_EQ(tf.transforms[0].header.frame_id, "world");
  EXPECT_EQ(tf.transforms[0].header.stamp_ns, 2000000003);
  EXPECT_EQ(tf.transforms[0].child_frame_id, "cam_color_optical_frame");
  EXPECT_EQ(tf.transforms[0].transform.translation[1], -0.25);
  EXPECT_EQ(tf.transforms[0].transform.rotation_xyzw[3], 0.70710678118654757);

  CdrWriter j(true);
  j.Header({1, ""});
  j.U32(2);
  j.String("base_yaw");
  j.String("finger");
  j.F64s({0.125, -3.5});
  j.F64s({});
  j.F64s({});
  const rosmsg::JointState joints = DecodeJointState(Data(j.bytes()), j.bytes().size(), "f: /joint_states");
  EXPECT_EQ(joints.name, (std::vector<std::string>{"base_yaw", "finger"}));
  EXPECT_EQ(joints.position, (std::vector<double>{0.125, -3.5}));
  EXPECT_TRUE(joints.velocity.empty());
}

TEST(Cdr, CutShortOrOtherEncapsulationIsBadInputNamingTheField) {
  rosmsg::Image image;
  image.encoding = "16UC1";
  image.data = std::vector<uint8_t>(100, 1);
  const std::string bytes = EncodeImage(image);
  EXPECT_INPUT_ERROR(DecodeImage(Data(bytes), bytes.size() - 1, "rec.mcap: /depth"), "rec.mcap: /depth: field 'data'");
  EXPECT_INPUT_ERROR(DecodeImage(Data(bytes), 2, "rec.mcap: /depth"), "CDR encapsulation header");
  std::string pl = bytes;
  pl[1] = 0x03;  // PL_CDR_LE
  EXPECT_INPUT_ERROR(DecodeImage(Data(pl), pl.size(), "rec.mcap: /depth"), "found 0x0003");
  CdrWriter w;
  w.U32(1000000);  // a sequence count far beyond the message
  EXPECT_INPUT_ERROR(DecodeTfMessage(Data(w.bytes()), w.bytes().size(), "f: /tf"), "a count of 1000000");
}

}  // namespace
}  // namespace p4d::rosbag2

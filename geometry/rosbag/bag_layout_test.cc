#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/rosbag/rosbag_import.h"
#include "core/test_util.h"

namespace p4d {
namespace {

TEST(BagLayout, RealsenseRosPrefersAlignedRawTopicsAndNamesCamerasByNamespace) {
  const std::vector<BagTopic> topics = {
      {"/cam_1/color/image_raw", "sensor_msgs/Image"},
      {"/cam_1/color/image_raw/compressed", "sensor_msgs/CompressedImage"},
      {"/cam_1/color/camera_info", "sensor_msgs/CameraInfo"},
      {"/cam_1/aligned_depth_to_color/image_raw/compressedDepth", "sensor_msgs/CompressedImage"},
      {"/cam_1/depth/image_rect_raw", "sensor_msgs/Image"},
      {"/cam_2/color/image_raw/compressed", "sensor_msgs/CompressedImage"},
      {"/cam_2/depth/image_rect_raw", "sensor_msgs/Image"},
      {"/cam_3/color/image_raw", "sensor_msgs/Image"},  // no depth: not a camera
      {"/tf_static", "tf2_msgs/TFMessage"}};
  std::string layout;
  const std::vector<BagCameraTopics> cameras = DetectBagCameras(topics, &layout);
  EXPECT_EQ(layout, "realsense-ros");
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras[0].name, "cam_1");
  EXPECT_EQ(cameras[0].color_topic, "/cam_1/color/image_raw");
  EXPECT_EQ(cameras[0].depth_topic, "/cam_1/aligned_depth_to_color/image_raw/compressedDepth");
  EXPECT_TRUE(cameras[0].depth_aligned);
  EXPECT_EQ(cameras[1].color_topic, "/cam_2/color/image_raw/compressed");
  EXPECT_EQ(cameras[1].depth_topic, "/cam_2/depth/image_rect_raw");
  EXPECT_EQ(cameras[1].depth_info_topic, "/cam_2/depth/camera_info");
  EXPECT_FALSE(cameras[1].depth_aligned);
}

TEST(BagLayout, RealsenseViewerStreamsOfOneDevice) {
  const std::vector<BagTopic> topics = {{"/device_0/sensor_0/Depth_0/image/data", "sensor_msgs/Image"},
                                        {"/device_0/sensor_0/Depth_0/info/camera_info", "sensor_msgs/CameraInfo"},
                                        {"/device_0/sensor_0/option/Depth_Units/value", "std_msgs/Float32"},
                                        {"/device_0/sensor_1/Color_0/image/data", "sensor_msgs/Image"},
                                        {"/device_0/sensor_1/Color_0/info/camera_info", "sensor_msgs/CameraInfo"}};
  std::string layout;
  const std::vector<BagCameraTopics> cameras = DetectBagCameras(topics, &layout);
  EXPECT_EQ(layout, "realsense-viewer");
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].name, "device_0");
  EXPECT_EQ(cameras[0].color_extrinsics_topic, "/device_0/sensor_1/Color_0/tf/0");
  EXPECT_EQ(cameras[0].depth_units_topic, "/device_0/sensor_0/option/Depth_Units/value");
  EXPECT_FALSE(cameras[0].depth_aligned);
}

TEST(BagLayout, TopicsSpecDerivesInfoTopicsAndRefusesOtherForms) {
  const BagCameraTopics camera = ParseTopicsSpec("front=/kinect/rgb/image/compressed,/kinect/depth/image");
  EXPECT_EQ(camera.name, "front");
  EXPECT_EQ(camera.color_info_topic, "/kinect/rgb/camera_info");
  EXPECT_EQ(camera.depth_info_topic, "/kinect/depth/camera_info");
  for (const char* bad : {"front", "=/a,/b", "front=/a", "front=/a,b", "../x=/a,/b", "f=/a,/b,/c,/d,/e"}) {
    SCOPED_TRACE(bad);
    EXPECT_INPUT_ERROR(ParseTopicsSpec(bad), "--topics: ");
  }
}

}  // namespace
}  // namespace p4d

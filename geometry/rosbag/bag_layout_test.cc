// The cameras of a bag's topics and the pairing of their images into frames (bag_layout.h): exact expectations on
// topic lists and stamps made up here.
#include "geometry/rosbag/bag_layout.h"

#include <gtest/gtest.h>

#include "core/error.h"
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

constexpr int64_t kMs = 1000000;  // nanoseconds

TEST(BagLayout, GivenCamerasAreCheckedAndNamedTopics) {
  const std::vector<BagTopic> topics = {{"/rgb", "sensor_msgs/CompressedImage"}, {"/depth", "sensor_msgs/Image"},
                                        {"/info", "sensor_msgs/CameraInfo"}};
  const auto file_of = [](const std::string& topic) { return "bag" + topic; };
  BagCameraTopics given;
  given.name = "front";
  given.color_topic = "/rgb";
  given.depth_topic = "/depth";
  std::string layout;
  const std::vector<BagCameraTopics> cameras = ChooseBagCameras(topics, {given}, "a.bag", file_of, &layout);
  EXPECT_EQ(layout, "--topics");
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].name, "front");
  given.depth_topic = "/info";
  EXPECT_INPUT_ERROR(ChooseBagCameras(topics, {given}, "a.bag", file_of, &layout),
                     "bag/info: /info: expected a topic of sensor_msgs/Image or CompressedImage, found a topic of "
                     "sensor_msgs/CameraInfo");
  given.depth_topic = "/none";
  EXPECT_INPUT_ERROR(ChooseBagCameras(topics, {given}, "a.bag", file_of, &layout),
                     "bag/none: /none: expected a topic of sensor_msgs/Image or CompressedImage, found no such topic "
                     "in the bags");
}

TEST(BagLayout, NoKnownLayoutNamesTheRecordingAndItsTopicCount) {
  const std::vector<BagTopic> topics = {{"/rgb", "sensor_msgs/Image"}, {"/tf_static", "tf2_msgs/TFMessage"}};
  std::string layout;
  EXPECT_INPUT_ERROR(ChooseBagCameras(topics, {}, "a.bag", [](const std::string& t) { return t; }, &layout),
                     "a.bag: topics: expected the realsense-ros or RealSense Viewer topics of a colour and a depth "
                     "camera (or --topics), found 2 topics, none of them such");
}

TEST(BagLayout, DetectedCamerasTakeTheLayoutsName) {
  const std::vector<BagTopic> topics = {{"/camera/color/image_raw", "sensor_msgs/Image"},
                                        {"/camera/aligned_depth_to_color/image_raw", "sensor_msgs/Image"}};
  std::string layout;
  const std::vector<BagCameraTopics> cameras =
      ChooseBagCameras(topics, {}, "a.bag", [](const std::string& t) { return t; }, &layout);
  EXPECT_EQ(layout, "realsense-ros");
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].name, "camera");
  EXPECT_EQ(cameras[0].depth_info_topic, "/camera/aligned_depth_to_color/camera_info");
}

TEST(BagLayout, NearestStampWithinToleranceTakesTheLaterOfATie) {
  const std::vector<int64_t> sorted = {10, 20, 40};
  EXPECT_EQ(NearestStamp(sorted, 15, 5), 1);
  EXPECT_EQ(NearestStamp(sorted, 15, 4), -1);
  EXPECT_EQ(NearestStamp(sorted, 0, 10), 0);
  EXPECT_EQ(NearestStamp(sorted, 50, 10), 2);
  EXPECT_EQ(NearestStamp(sorted, 31, 100), 2);
  EXPECT_EQ(NearestStamp({}, 0, 100), -1);
}

TEST(BagLayout, FramesTakeEveryCamerasNearestImagesAndDropTheIncomplete) {
  CameraStamps first, second;
  first.color_ns = {0, 33 * kMs, 66 * kMs, 100 * kMs};
  first.depth_ns = {1 * kMs, 34 * kMs, 80 * kMs, 101 * kMs};
  second.color_ns = {2 * kMs, 35 * kMs, 99 * kMs};  // none within 20 ms of 66 ms: that frame is dropped
  second.depth_ns = {2 * kMs, 36 * kMs, 98 * kMs};
  const PairedFrames frames = PairFrames({first, second}, 20 * kMs, 0);
  EXPECT_EQ(frames.reference_ns, (std::vector<int64_t>{0, 33 * kMs, 100 * kMs}));
  EXPECT_EQ(frames.color_ns[0], (std::vector<int64_t>{0, 33 * kMs, 100 * kMs}));
  EXPECT_EQ(frames.depth_ns[0], (std::vector<int64_t>{1 * kMs, 34 * kMs, 101 * kMs}));
  EXPECT_EQ(frames.color_ns[1], (std::vector<int64_t>{2 * kMs, 35 * kMs, 99 * kMs}));
  EXPECT_EQ(frames.depth_ns[1], (std::vector<int64_t>{2 * kMs, 36 * kMs, 98 * kMs}));
  EXPECT_EQ(frames.reference_frames_dropped, 1);
  // The first camera's 66 ms colour and 80 ms depth were paired before the second camera dropped the frame.
  EXPECT_EQ(frames.max_sync_offset_ms, (std::vector<double>{14, 2}));
  const PairedFrames two = PairFrames({first, second}, 20 * kMs, 2);
  EXPECT_EQ(two.reference_ns, (std::vector<int64_t>{0, 33 * kMs}));
  EXPECT_EQ(two.reference_frames_dropped, 0);
}

TEST(BagLayout, AnImageMakesOneFrameAtMost) {
  CameraStamps camera;
  camera.color_ns = {0, 10 * kMs};
  camera.depth_ns = {5 * kMs};  // the nearest depth of both colour images
  const PairedFrames frames = PairFrames({camera}, 20 * kMs, 0);
  EXPECT_EQ(frames.reference_ns, (std::vector<int64_t>{0}));
  EXPECT_EQ(frames.depth_ns[0], (std::vector<int64_t>{5 * kMs}));
  EXPECT_EQ(frames.reference_frames_dropped, 1);
  EXPECT_EQ(frames.max_sync_offset_ms, (std::vector<double>{5}));
}

}  // namespace
}  // namespace p4d

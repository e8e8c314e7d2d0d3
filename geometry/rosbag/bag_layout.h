// Which topics of a bag make which camera, and which images make which frame (rosbag_import.h): the common RGB-D
// layouts (realsense-ros, RealSense Viewer) or --topics, and the pairing of every camera's colour and depth images by
// their header stamps. Plain functions of topic lists and stamps: no bag is read here.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace p4d {

// One camera's topics. Info topics may be empty (derived: the image topic's sibling `camera_info`).
struct BagCameraTopics {
  std::string name;              // camera name in the rig (a folder name)
  std::string color_topic;       // sensor_msgs/Image or sensor_msgs/CompressedImage
  std::string color_info_topic;  // sensor_msgs/CameraInfo
  std::string depth_topic;       // sensor_msgs/Image or CompressedImage (compressedDepth transport)
  std::string depth_info_topic;  // sensor_msgs/CameraInfo; may stay empty when the depth is aligned
  bool depth_aligned = false;    // the depth is registered to colour already (aligned_depth_to_color)
  // RealSense Viewer bags: the streams' extrinsics topics (geometry_msgs/Transform) and the depth units option.
  std::string color_extrinsics_topic, depth_extrinsics_topic, depth_units_topic;
};

// A topic of a bag and its message type.
struct BagTopic {
  std::string topic;
  std::string datatype;  // "sensor_msgs/Image"
};

// The message type of `topic` among `topics`, "" when there is no such topic.
std::string TopicType(const std::vector<BagTopic>& topics, const std::string& topic);

// The cameras of a known layout among `topics`: realsense-ros (NS/color/image_raw with NS/aligned_depth_to_color/
// image_raw or NS/depth/image_rect_raw, raw or compressed) or RealSense Viewer (/device_D/sensor_S/Color_0/image/data
// with .../Depth_0/image/data). `layout` says which ("realsense-ros", "realsense-viewer"); empty when none matched.
std::vector<BagCameraTopics> DetectBagCameras(const std::vector<BagTopic>& topics, std::string* layout);

// --topics NAME=COLOR,DEPTH[,COLOR_INFO[,DEPTH_INFO]]: InputError naming the flag for another form.
BagCameraTopics ParseTopicsSpec(const std::string& spec);

// The cameras of a recording with `topics`: `given` (--topics; `layout` "--topics") or, when it is empty, those
// DetectBagCameras finds (`layout` its name). InputError "<recording>: topics: ..." when none is found, and
// "<file_of(topic)>: <topic>: ..." for a camera's colour or depth topic that is missing or of another type than
// sensor_msgs/Image or CompressedImage.
std::vector<BagCameraTopics> ChooseBagCameras(const std::vector<BagTopic>& topics,
                                              const std::vector<BagCameraTopics>& given, const std::string& recording,
                                              const std::function<std::string(const std::string&)>& file_of,
                                              std::string* layout);

// The index of the stamp in `sorted` nearest to `ns` within `tolerance_ns` (the later one of a tie), or -1.
int64_t NearestStamp(const std::vector<int64_t>& sorted, int64_t ns, int64_t tolerance_ns);

// One camera's image header stamps, nanoseconds, sorted.
struct CameraStamps {
  std::vector<int64_t> color_ns, depth_ns;
};

// The frames of a recording: per frame and camera the stamps of the colour and depth image it uses.
struct PairedFrames {
  std::vector<int64_t> reference_ns;                     // the first camera's colour stamps: the episode's clock
  std::vector<std::vector<int64_t>> color_ns, depth_ns;  // [camera][frame]
  int64_t reference_frames_dropped = 0;  // first-camera colour images with another image missing within tolerance
  // Per camera the largest colour-depth and colour-reference offset of the pairs taken, milliseconds (also of the
  // cameras before the one that dropped a frame).
  std::vector<double> max_sync_offset_ms;
};

// Each colour image of the first camera (up to `max_frames` frames, 0 = all) becomes a frame when every camera has a
// colour image within `tolerance_ns` of it and a depth image within `tolerance_ns` of that colour image (the nearest
// ones), none of them used by an earlier frame; otherwise it is dropped and counted.
PairedFrames PairFrames(const std::vector<CameraStamps>& cameras, int64_t tolerance_ns, int64_t max_frames);

}  // namespace p4d

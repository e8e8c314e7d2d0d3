# ROS 2 recordings (rosbag2: MCAP and sqlite3 .db3, CDR messages): the only library that links libzstd, liblz4,
# zlib and libsqlite3 (PRIVATE). No ROS types: messages decode to ros_messages.h, which geometry/rosbag/ shares.
add_library(p4d_rosbag2 cdr.cc mcap.cc rosbag2.cc)
target_link_libraries(p4d_rosbag2 PUBLIC p4d_core PRIVATE p4d_warnings PkgConfig::ROSBAG2_LIBS yaml-cpp)
p4d_add_test(rosbag2_test SOURCES cdr_test.cc mcap_test.cc rosbag2_test.cc LIBS p4d_rosbag2 PkgConfig::ROSBAG2_LIBS)

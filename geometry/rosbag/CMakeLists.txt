# ROS bags as episodes (p4d import rosbag): ROS 1 bags through the ROS bag libraries (the only library that links
# them, PRIVATE), ROS 2 recordings through p4d_rosbag2; one importer after the message level.
add_library(p4d_rosbag rosbag_import.cc bag_layout.cc bag_messages.cc ros1_reader.cc ros2_reader.cc)
target_link_libraries(p4d_rosbag PUBLIC p4d_geometry PRIVATE p4d_warnings p4d_ros p4d_rosbag2 ${OpenCV_LIBS})
target_include_directories(p4d_rosbag SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
p4d_add_test(rosbag_test SOURCES bag_layout_test.cc bag_messages_test.cc rosbag_import_test.cc
  LIBS p4d_rosbag p4d_ros ${OpenCV_LIBS})

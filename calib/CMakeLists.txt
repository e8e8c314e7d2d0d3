add_library(p4d_calib
  apriltag_family.cc
  calibrate.cc
  detect.cc
  detect_episode.cc
  report.cc
  target.cc
  video_sync.cc
)
target_link_libraries(p4d_calib
  PUBLIC p4d_geometry
  PRIVATE p4d_warnings p4d_apriltag Ceres::ceres ${OpenCV_LIBS})
target_include_directories(p4d_calib SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

p4d_add_test(calib_test SOURCES target_test.cc detect_test.cc detect_episode_test.cc calibrate_test.cc report_test.cc
             charuco_test.cc video_sync_test.cc LIBS p4d_calib p4d_apriltag ${OpenCV_LIBS})
if(TARGET calib_test)
  target_include_directories(calib_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()

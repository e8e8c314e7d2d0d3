add_library(p4d_calib
  apriltag_family.cc
  target.cc
)
target_link_libraries(p4d_calib
  PUBLIC p4d_geometry
  PRIVATE p4d_warnings p4d_apriltag)

p4d_add_test(calib_test SOURCES target_test.cc LIBS p4d_calib p4d_apriltag)

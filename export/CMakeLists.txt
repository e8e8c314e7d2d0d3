add_library(p4d_export
  h264_writer.cc
  overlay.cc
  ply.cc
  tapvid_npz.cc
  view.cc
)
target_link_libraries(p4d_export
  PUBLIC p4d_tracks
  PRIVATE p4d_warnings PkgConfig::LIBZIP PkgConfig::LIBAV nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(p4d_export SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

p4d_add_test(export_test SOURCES ply_test.cc overlay_test.cc tapvid_npz_test.cc h264_writer_test.cc
  LIBS p4d_export ${OpenCV_LIBS})

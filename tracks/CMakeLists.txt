# The tracks arrays, their HDF5 file and TAPVid-3D metrics: what every consumer of tracks needs, and no more.
add_library(p4d_tracks
  tracks.cc
  tracks_io.cc
  h5_output.cc
  metrics.cc
  static_gt.cc
)
target_link_libraries(p4d_tracks
  PUBLIC p4d_geometry
  PRIVATE p4d_warnings p4d_hdf5)

p4d_add_test(tracks_test SOURCES tracks_test.cc tracks_io_test.cc metrics_test.cc static_gt_test.cc LIBS p4d_tracks)

add_subdirectory(sim)
add_subdirectory(tracker)

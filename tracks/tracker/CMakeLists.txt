# The multi-view tracker and the naive-flow baseline (OpenCV's flow, CGAL's Delaunay graph, PRIVATE). The robot's
# kinematics come in through geometry/known_bodies.h, so MuJoCo stays out.
add_library(p4d_tracker
  flow_baseline.cc
  follow.cc
  frame_tracker.cc
  neighbour_graph.cc
  normals.cc
  part_fit.cc
  point_filter.cc
  queries.cc
  tracker.cc
  view.cc
  visibility.cc
)
target_link_libraries(p4d_tracker
  PUBLIC p4d_tracks
  PRIVATE p4d_warnings ${OpenCV_LIBS} CGAL::CGAL)
target_include_directories(p4d_tracker SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

p4d_add_test(tracker_test
  SOURCES tracker_test.cc neighbour_graph_test.cc part_fit_test.cc visibility_test.cc queries_test.cc
    point_filter_test.cc follow_test.cc
  LIBS p4d_tracker ${OpenCV_LIBS})

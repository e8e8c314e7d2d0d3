cmake_minimum_required(VERSION 3.22)
# C is enabled because FindHDF5 needs it.
project(P4D VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(P4D_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(P4D_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
# The sanitizer job (scripts/sanitize.sh): everything built with AddressSanitizer + UndefinedBehaviorSanitizer in its
# own build folder; P4D_FUZZ adds the libFuzzer harnesses (fuzz/, clang only) and coverage instrumentation.
option(P4D_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(P4D_FUZZ "Build the libFuzzer harnesses of the readers (clang; implies P4D_SANITIZE)" OFF)
if(P4D_FUZZ)
  set(P4D_SANITIZE ON)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "P4D_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(P4D_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- Dependencies: all from Debian 12 packages (scripts/setup.sh installs them). ----
# The whole design card is found here so that a missing package fails at configure time, not in a later issue.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs video videoio calib3d aruco)
# libjpeg directly for decoding (geometry/image.cc: its warnings counted instead of printed); the one OpenCV uses.
find_package(JPEG REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common filters kdtree search segmentation sample_consensus registration)
find_package(CGAL 5.5 REQUIRED)
find_package(octomap 1.9 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag>=3.3)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
# H.264 overlay videos with a chosen x264 preset (OpenCV's VideoWriter cannot set one): FFmpeg's own libraries.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil)
# ROS 2 recordings (geometry/rosbag2/): MCAP chunks in zstd or lz4, CRC32 (zlib), sqlite3 .db3 files.
pkg_check_modules(ROSBAG2_LIBS REQUIRED IMPORTED_TARGET libzstd liblz4 zlib sqlite3)
find_package(HDF5 1.10 REQUIRED COMPONENTS C CXX)
find_package(mujoco 2.2.2 REQUIRED)
# Headless OpenGL for MuJoCo's renderer (Mesa's EGL) and an XML parser for re-rooting MJCF asset paths.
find_package(OpenGL REQUIRED COMPONENTS EGL)
find_package(tinyxml2 REQUIRED)
find_package(Torch REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
if(P4D_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(P4D_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# HDF5 as one imported target, so consumers can link it PRIVATE like everything else.
add_library(p4d_hdf5 INTERFACE)
target_include_directories(p4d_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(p4d_hdf5 INTERFACE ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})
target_compile_definitions(p4d_hdf5 INTERFACE ${HDF5_DEFINITIONS})

# Debian splits libapriltag: image_u8, zarray and friends live in libapriltag-utils, which apriltag.pc omits.
find_library(APRILTAG_UTILS_LIBRARY NAMES apriltag-utils)
add_library(p4d_apriltag INTERFACE)
target_link_libraries(p4d_apriltag INTERFACE PkgConfig::APRILTAG)
if(APRILTAG_UTILS_LIBRARY)
  target_link_libraries(p4d_apriltag INTERFACE ${APRILTAG_UTILS_LIBRARY})
endif()

add_library(p4d_pcl INTERFACE)
target_include_directories(p4d_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
# The components used, not ${PCL_LIBRARIES}: that also names VTK, Qt and Boost (PCL's visualisation and I/O, which
# P4D does not use), whose loading was a third of every process's start.
target_link_libraries(p4d_pcl INTERFACE ${PCL_COMMON_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
                      ${PCL_SEARCH_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES}
                      ${PCL_REGISTRATION_LIBRARIES})

# ROS 1 bag reading (Debian's librosbag-storage-dev, libsensor-msgs-dev, libtf2-msgs-dev; no ROS installation):
# rosbag_storage's headers include Debian's ROS 2 pluginlib / class_loader / rcutils, which live in their own
# include folders, and its pkg-config file names a pluginlib.pc Debian lacks.
find_library(ROSBAG_STORAGE_LIBRARY NAMES rosbag_storage REQUIRED)
find_library(ROSCPP_SERIALIZATION_LIBRARY NAMES roscpp_serialization REQUIRED)
find_library(ROSTIME_LIBRARY NAMES rostime REQUIRED)
find_library(ROS_CPP_COMMON_LIBRARY NAMES cpp_common REQUIRED)
find_library(CONSOLE_BRIDGE_LIBRARY NAMES console_bridge REQUIRED)
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
find_path(SENSOR_MSGS_INCLUDE_DIR sensor_msgs/Image.h REQUIRED)
find_path(TF2_MSGS_INCLUDE_DIR tf2_msgs/TFMessage.h REQUIRED)
add_library(p4d_ros INTERFACE)
target_include_directories(p4d_ros SYSTEM INTERFACE ${ROSBAG_INCLUDE_DIR} ${SENSOR_MSGS_INCLUDE_DIR}
                           ${TF2_MSGS_INCLUDE_DIR} /usr/include/pluginlib /usr/include/class_loader
                           /usr/include/rcutils /usr/include/rcpputils /usr/include/ament_index_cpp)
target_link_libraries(p4d_ros INTERFACE ${ROSBAG_STORAGE_LIBRARY} ${ROSCPP_SERIALIZATION_LIBRARY} ${ROSTIME_LIBRARY}
                      ${ROS_CPP_COMMON_LIBRARY} ${CONSOLE_BRIDGE_LIBRARY})

# Warnings for our own code only.
add_library(p4d_warnings INTERFACE)
target_compile_options(p4d_warnings INTERFACE -Wall -Wextra -Wno-sign-compare)

if(P4D_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
endif()

# Files per unity batch (CMake UNITY_BUILD) for the targets whose files all include the same heavy headers: the
# tests and the command line. Clean builds parse those headers once per batch instead of once per file.
set(P4D_UNITY_BATCH 4 CACHE STRING "Files per unity batch of the tests and the CLI (0 = one batch per target)")

# p4d_add_test(NAME SOURCES... LIBS ...): one gtest binary beside the code, registered with CTest.
function(p4d_add_test name)
  if(NOT P4D_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  # Test files share their heavy headers (GoogleTest, Eigen, OpenCV): compiled in unity batches of P4D_UNITY_BATCH.
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${P4D_UNITY_BATCH})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} p4d_warnings GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "P4D_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# Libraries, in dependency order (docs/architecture.md draws them): core <- geometry (<- geometry/segment) <- calib;
# geometry <- tracks (<- tracks/sim, tracks/tracker) <- export, train; everything <- annotate.
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(calib)
add_subdirectory(tracks)
add_subdirectory(export)
add_subdirectory(viewer)
add_subdirectory(train)
add_subdirectory(annotate)
if(P4D_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(P4D_FUZZ)
  add_subdirectory(fuzz)
endif()

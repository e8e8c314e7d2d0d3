// Fuzzes ReadPoseFile (per-frame "frame tx ty tz qx qy qz qw" lines of moving cameras; geometry/rig.h).
#include "fuzz/fuzz_util.h"
#include "geometry/rig.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = p4d::fuzz::WriteInput("poses.txt", data, size);
  p4d::fuzz::ExpectOnlyInputErrors([&] { p4d::ReadPoseFile(path); });
  return 0;
}

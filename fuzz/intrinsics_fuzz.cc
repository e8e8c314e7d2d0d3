// Fuzzes ReadIntrinsicsFile (P4D YAML or OpenCV FileStorage intrinsics; geometry/rig.h).
#include "fuzz/fuzz_util.h"
#include "geometry/rig.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = p4d::fuzz::WriteInput("intrinsics.yaml", data, size);
  p4d::fuzz::ExpectOnlyInputErrors([&] { p4d::ReadIntrinsicsFile(path); });
  return 0;
}

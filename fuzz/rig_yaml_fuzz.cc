// Fuzzes ReadRig (rig.yaml; geometry/rig.h). The file may name an intrinsics or poses file next to it:
// WorkFolder() holds one of each so that those paths are followed too.
#include "fuzz/fuzz_util.h"
#include "geometry/rig.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool companions = [] {
    const std::string poses = "0 0 0 1 0 0 0 1\n1 0.1 0 1 0 0 0 1\n";
    const std::string intrinsics = "width: 64\nheight: 48\nfx: 50\nfy: 50\ncx: 32\ncy: 24\n";
    p4d::fuzz::WriteInput("poses.txt", reinterpret_cast<const uint8_t*>(poses.data()), poses.size());
    p4d::fuzz::WriteInput("intrinsics.yaml", reinterpret_cast<const uint8_t*>(intrinsics.data()), intrinsics.size());
    return true;
  }();
  (void)companions;
  const std::string path = p4d::fuzz::WriteInput("rig.yaml", data, size);
  p4d::fuzz::ExpectOnlyInputErrors([&] { p4d::ReadRig(path); });
  return 0;
}

// Fuzzes ReadMasksFile (masks.yaml: mask values, labels and bodies; geometry/masks_file.h).
#include "fuzz/fuzz_util.h"
#include "geometry/masks_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = p4d::fuzz::WriteInput("masks.yaml", data, size);
  p4d::fuzz::ExpectOnlyInputErrors([&] { p4d::ReadMasksFile(path); });
  return 0;
}

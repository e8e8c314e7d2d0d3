// Fuzzes the image readers (geometry/image.h): header checks before decoding, then OpenCV's PNG / JPEG decoders.
// The first byte picks the reader (colour, depth, label, grey); the rest is the file.
#include "fuzz/fuzz_util.h"
#include "geometry/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string path = p4d::fuzz::WriteInput("image.png", data + 1, size - 1);
  p4d::fuzz::ExpectOnlyInputErrors([&] {
    switch (data[0] % 4) {
      case 0: p4d::LoadColorImage(path); break;
      case 1: p4d::LoadDepthImage(path); break;
      case 2: p4d::LoadLabelImage(path); break;
      default: p4d::LoadGreyImage(path); break;
    }
  });
  return 0;
}

// Fuzzes the TUM RGB-D folder reader (OpenEpisode on rgb.txt, depth.txt, groundtruth.txt; geometry/episode.h).
// The input is the three lists separated by lines "%%"; WorkFolder()/tum holds rgb/1.png and depth/1.png (empty
// files: opening an episode does not decode images) so that lists naming them reach the association code.
#include <algorithm>
#include <cstring>

#include "fuzz/fuzz_util.h"
#include "geometry/episode.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool images = [] {
    p4d::fuzz::WriteInput("tum/rgb/1.png", nullptr, 0);
    p4d::fuzz::WriteInput("tum/depth/1.png", nullptr, 0);
    return true;
  }();
  (void)images;
  static const char* const kLists[] = {"tum/rgb.txt", "tum/depth.txt", "tum/groundtruth.txt"};
  static const char kSeparator[] = "\n%%\n";
  const char* text = reinterpret_cast<const char*>(data);
  const char* end = text + size;
  for (const char* list : kLists) {
    const char* next = std::search(text, end, kSeparator, kSeparator + std::strlen(kSeparator));
    p4d::fuzz::WriteInput(list, reinterpret_cast<const uint8_t*>(text), next - text);
    text = next == end ? end : next + std::strlen(kSeparator);
  }
  p4d::fuzz::ExpectOnlyInputErrors([&] { p4d::OpenEpisode((p4d::fuzz::WorkFolder() / "tum").string()); });
  return 0;
}

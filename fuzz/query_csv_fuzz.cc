// Fuzzes ReadPixelQueries (the `camera,frame,u,v` CSV of `p4d track --query-pixels`; tracks/tracker/tracker.h).
#include "fuzz/fuzz_util.h"
#include "tracks/tracker/tracker.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = p4d::fuzz::WriteInput("queries.csv", data, size);
  p4d::fuzz::ExpectOnlyInputErrors([&] { p4d::ReadPixelQueries(path); });
  return 0;
}

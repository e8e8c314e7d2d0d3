// The file name of a frame in the episode layout (docs/formats.md): its frame number, zero-padded to six digits at
// least (000042.png; 1234567.png), then the extension.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace p4d {

constexpr int kFrameNameDigits = 6;

// FrameFileName(42) = "000042.png"; FrameFileName(42, ".jpg") = "000042.jpg"; FrameFileName(42, "") = "000042".
inline std::string FrameFileName(int64_t frame, const std::string& extension = ".png") {
  char digits[32];
  std::snprintf(digits, sizeof(digits), "%0*lld", kFrameNameDigits, static_cast<long long>(frame));
  return digits + extension;
}

}  // namespace p4d

// Fuzzes ReadTapvidNpz (TAPVid-3D .npz; export/tapvid_npz.h). Structure-aware: a zip's CRCs would refuse almost
// every mutated byte before the .npy parser sees it, so the input describes the archive's entries and the harness
// writes a valid zip of them. Input: entries of [name byte][length, 2 bytes little-endian][.npy bytes]; the name
// byte's low 7 bits pick one of kNames (the last is an unknown array, which the reader ignores), its high bit
// deflates the entry.
#include <zip.h>

#include <memory>
#include <string>
#include <vector>

#include "fuzz/fuzz_util.h"
#include "export/tapvid_npz.h"

namespace {

const char* const kNames[] = {"tracks_XYZ.npy",  "visibility.npy",     "queries_xyt.npy",
                              "fx_fy_cx_cy.npy", "extrinsics_w2c.npy", "other.npy"};
constexpr size_t kNameCount = sizeof(kNames) / sizeof(kNames[0]);
constexpr size_t kEntryHeaderBytes = 3;

p4d::RigCamera Camera() {
  p4d::RigCamera camera;
  camera.name = "cam0";
  camera.intrinsics.width = 64;
  camera.intrinsics.height = 48;
  camera.intrinsics.fx = camera.intrinsics.fy = 50;
  camera.intrinsics.cx = 32;
  camera.intrinsics.cy = 24;
  camera.static_world_from_camera = Eigen::Isometry3d::Identity();
  return camera;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const p4d::RigCamera camera = Camera();
  const std::string path = (p4d::fuzz::WorkFolder() / "tracks.npz").string();
  int error = 0;
  zip_t* archive = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error);
  if (archive == nullptr) abort();
  std::vector<std::string> contents;  // zip_source_buffer does not copy: kept until zip_close
  contents.reserve(size / kEntryHeaderBytes + 1);
  for (size_t at = 0; at + kEntryHeaderBytes <= size;) {
    const char* name = kNames[(data[at] & 0x7F) % kNameCount];
    const bool deflate = (data[at] & 0x80) != 0;  // the high bit: deflated (numpy.savez_compressed), else stored
    const size_t length = std::min<size_t>(data[at + 1] | (data[at + 2] << 8), size - at - kEntryHeaderBytes);
    contents.emplace_back(reinterpret_cast<const char*>(data + at + kEntryHeaderBytes), length);
    at += kEntryHeaderBytes + length;
    zip_source_t* source = zip_source_buffer(archive, contents.back().data(), contents.back().size(), 0);
    const zip_int64_t index = zip_file_add(archive, name, source, ZIP_FL_OVERWRITE);
    if (index < 0) abort();
    zip_set_file_compression(archive, index, deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
  }
  if (zip_close(archive) != 0) abort();
  p4d::fuzz::ExpectOnlyInputErrors([&] { p4d::ReadTapvidNpz(path, camera, {}); });
  return 0;
}

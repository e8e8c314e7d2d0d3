#include "export/tapvid_npz.h"

#include <zip.h>

#include <cstring>
#include <array>
#include <map>
#include <memory>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace p4d {
namespace {

// One .npy array: dtype descr ('<f8', '<f4', '|b1', '|u1'), shape, raw little-endian bytes.
struct NpyArray {
  std::string descr;
  std::vector<size_t> shape;
  std::string data;
  size_t count() const {
    size_t n = 1;
    for (size_t d : shape) n *= d;
    return n;
  }
};

std::string NpyBytes(const std::string& descr, const std::vector<size_t>& shape, const void* data, size_t bytes) {
  std::ostringstream header;
  header << "{'descr': '" << descr << "', 'fortran_order': False, 'shape': (";
  for (size_t i = 0; i < shape.size(); ++i) header << shape[i] << (shape.size() == 1 || i + 1 < shape.size() ? ", " : "");
  header << "), }";
  std::string text = header.str();
  // Magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple of 64, ending in '\n'.
  const size_t unpadded = 10 + text.size() + 1;
  text.append((64 - unpadded % 64) % 64, ' ');
  text += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(text.size() & 0xff);
  out += static_cast<char>(text.size() >> 8);
  out += text;
  out.append(static_cast<const char*>(data), bytes);
  return out;
}

NpyArray ParseNpy(const std::string& bytes, const std::string& where) {
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) {
    throw InputError(where, "header", "a .npy array", "no NUMPY magic");
  }
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_length = 0, offset = 0;
  if (major == 1) {
    header_length = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    offset = 10;
  } else {
    if (bytes.size() < 12) throw InputError(where, "header", "a .npy array", "a truncated header");
    for (int k = 0; k < 4; ++k) header_length |= static_cast<size_t>(static_cast<unsigned char>(bytes[8 + k])) << (8 * k);
    offset = 12;
  }
  if (offset + header_length > bytes.size()) throw InputError(where, "header", "a .npy array", "a truncated header");
  const std::string header = bytes.substr(offset, header_length);
  NpyArray array;
  const size_t descr = header.find("'descr'");
  const size_t quote = header.find('\'', header.find(':', descr) + 1);
  if (descr == std::string::npos || quote == std::string::npos) throw InputError(where, "descr", "a dtype", header);
  array.descr = header.substr(quote + 1, header.find('\'', quote + 1) - quote - 1);
  if (header.find("'fortran_order': True") != std::string::npos) {
    throw InputError(where, "fortran_order", "C order", "Fortran order");
  }
  const size_t open = header.find('(', header.find("'shape'")), close = header.find(')', open);
  std::istringstream dims(header.substr(open + 1, close - open - 1));
  std::string token;
  while (std::getline(dims, token, ',')) {
    if (token.find_first_not_of(" ") == std::string::npos) continue;
    const size_t first = token.find_first_not_of(" "), last = token.find_last_not_of(" ");
    const std::string digits = token.substr(first, last - first + 1);
    if (digits.empty() || digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) {
      throw InputError(where, "shape", "dimensions as whole numbers below 10^18", "'" + digits + "'");
    }
    array.shape.push_back(std::stoull(digits));
  }
  array.data = bytes.substr(offset + header_length);
  // The declared size must fit the bytes there are: checked without overflow before anything uses it.
  const size_t item = array.descr.size() >= 3 && array.descr[2] >= '1' && array.descr[2] <= '8'
                          ? static_cast<size_t>(array.descr[2] - '0') : 1;
  const size_t capacity = array.data.size() / item;
  size_t count = 1;
  for (size_t d : array.shape) {
    if (d != 0 && count > capacity / d) {
      throw InputError(where, "shape",
                       "a shape whose size fits the file's " + std::to_string(array.data.size()) + " data bytes",
                       "a larger one");
    }
    count *= d;
  }
  return array;
}

// The largest .npy entry read: 2^31 float64 values (the tracks files' limit, e.g. 100k points x 7000 frames x 3).
constexpr uint64_t kMaxEntryBytes = (uint64_t{1} << 31) * 8;
constexpr size_t kReadPieceBytes = size_t{1} << 20;

struct ZipCloser {
  void operator()(zip_t* archive) const { zip_discard(archive); }
};

std::map<std::string, NpyArray> ReadNpz(const std::string& path) {
  int error = 0;
  std::unique_ptr<zip_t, ZipCloser> archive(zip_open(path.c_str(), ZIP_RDONLY, &error));
  if (!archive) throw InputError(path, "file", "a .npz (zip) archive", "an unreadable file or another format");
  std::map<std::string, NpyArray> arrays;
  const zip_int64_t entries = zip_get_num_entries(archive.get(), 0);
  for (zip_int64_t i = 0; i < entries; ++i) {
    zip_stat_t stat;
    zip_stat_init(&stat);
    if (zip_stat_index(archive.get(), i, 0, &stat) != 0 || !(stat.valid & ZIP_STAT_NAME) || stat.name == nullptr) {
      throw InputError(path, "entry " + std::to_string(i), "a readable zip entry", "an unreadable one");
    }
    std::string name = stat.name;
    if (name.size() < 4 || name.compare(name.size() - 4, 4, ".npy") != 0) continue;
    if ((stat.valid & ZIP_STAT_SIZE) && stat.size > kMaxEntryBytes) {
      throw InputError(path, name, "an entry of at most " + std::to_string(kMaxEntryBytes) + " bytes",
                       std::to_string(stat.size) + " bytes");
    }
    std::unique_ptr<zip_file_t, decltype(&zip_fclose)> file(zip_fopen_index(archive.get(), i, 0), &zip_fclose);
    if (!file) throw InputError(path, name, "a readable entry", "an unreadable one");
    // Read in pieces: memory grows with the bytes that are there, not with the size the entry declares.
    std::string bytes;
    std::vector<char> piece(kReadPieceBytes);
    for (zip_int64_t read; (read = zip_fread(file.get(), piece.data(), piece.size())) != 0;) {
      if (read < 0) throw InputError(path, name, "a readable entry", zip_file_strerror(file.get()));
      if (bytes.size() + read > kMaxEntryBytes) {
        throw InputError(path, name, "an entry of at most " + std::to_string(kMaxEntryBytes) + " bytes", "more");
      }
      bytes.append(piece.data(), read);
    }
    name.resize(name.size() - 4);
    arrays[name] = ParseNpy(bytes, path + ": " + name);
  }
  return arrays;
}

const NpyArray& Require(const std::map<std::string, NpyArray>& arrays, const std::string& path,
                        const std::string& name, const std::vector<std::string>& dtypes, size_t rank) {
  const auto it = arrays.find(name);
  if (it == arrays.end()) throw InputError(path, name, "an array", "none");
  bool known = false;
  for (const std::string& d : dtypes) known = known || it->second.descr == d;
  if (!known) {
    std::string list;
    for (const std::string& d : dtypes) list += (list.empty() ? "" : " or ") + d;
    throw InputError(path, name, "dtype " + list, it->second.descr);
  }
  if (it->second.shape.size() != rank) {
    throw InputError(path, name, std::to_string(rank) + " dimensions", std::to_string(it->second.shape.size()));
  }
  if (it->second.data.size() < it->second.count() * (it->second.descr[2] - '0')) {
    throw InputError(path, name, "data for its shape", "fewer bytes");
  }
  return it->second;
}

std::string ShapeText(const std::vector<size_t>& shape) {
  std::string text = "[";
  for (size_t i = 0; i < shape.size(); ++i) text += (i ? ", " : "") + std::to_string(shape[i]);
  return text + "]";
}

// T and N of an npz: both fit the tracks' int indices.
constexpr size_t kMaxFramesOrPoints = size_t{1} << 30;
// How far from a rotation (|R^T R - I|, max element) and from [0 0 0 1] an extrinsics matrix may be (float32
// files round at 1e-7).
constexpr double kRigidTolerance = 1e-4;
// An npz's fx_fy_cx_cy (when it has one) must agree with the camera's intrinsics to this relative difference: a file
// of another camera or image size differs by far more, and its tracks_XYZ are in that camera's frame.
constexpr double kIntrinsicsTolerance = 0.01;

// extrinsics_w2c[t] must be a rigid transform: an orthonormal rotation with determinant +1 and a last row
// [0 0 0 1] (all zeros, or a projection matrix, would give NaN or distorted tracks).
void RequireRigid(const Eigen::Matrix4d& m, const std::string& path, size_t t) {
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orthogonality = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double last_row = (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  if (!m.allFinite() || !(orthogonality <= kRigidTolerance) || !(last_row <= kRigidTolerance) || r.determinant() < 0) {
    throw InputError(path, "extrinsics_w2c[" + std::to_string(t) + "]",
                     "a rigid transform (orthonormal rotation, last row 0 0 0 1)",
                     m.allFinite() ? "another matrix" : "NaN or infinity");
  }
}

// "535.4 539.2 320.1 247.6": four numbers of an error message.
std::string FourNumbers(const std::array<double, 4>& values) {
  std::ostringstream text;
  text.precision(6);
  for (size_t i = 0; i < values.size(); ++i) text << (i ? " " : "") << values[i];
  return text.str();
}

double Element(const NpyArray& array, size_t i) {
  if (array.descr == "<f8") {
    double v;
    std::memcpy(&v, array.data.data() + 8 * i, 8);
    return v;
  }
  if (array.descr == "<f4") {
    float v;
    std::memcpy(&v, array.data.data() + 4 * i, 4);
    return v;
  }
  return static_cast<unsigned char>(array.data[i]);  // |b1, |u1
}

}  // namespace

void WriteTapvidNpz(const Tracks& tracks, const RigCamera& camera, const std::vector<int64_t>& frame_numbers,
                    const std::string& path) {
  const size_t T = tracks.num_frames, N = tracks.num_points;
  P4D_CHECK(frame_numbers.size() == T, "one frame number per track frame");
  int camera_in_tracks = -1;
  for (size_t c = 0; c < tracks.camera_names.size(); ++c) {
    if (tracks.camera_names[c] == camera.name) camera_in_tracks = static_cast<int>(c);
  }
  std::vector<double> xyz(T * N * 3), extrinsics(T * 16);
  std::vector<uint8_t> visibility(T * N);
  std::vector<float> queries(N * 3);
  std::vector<Eigen::Isometry3d> camera_from_world(T);
  for (size_t t = 0; t < T; ++t) {
    camera_from_world[t] = camera.WorldFromCamera(frame_numbers[t]).inverse();
    Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> w2c(&extrinsics[16 * t]);
    w2c = camera_from_world[t].matrix();
    for (size_t n = 0; n < N; ++n) {
      const Eigen::Vector3d p = camera_from_world[t] * tracks.point(t, n).cast<double>();
      for (int d = 0; d < 3; ++d) xyz[(t * N + n) * 3 + d] = p[d];
      visibility[t * N + n] = camera_in_tracks >= 0 ? tracks.visible_in(camera_in_tracks, t, n)
                                                    : tracks.visible[t * N + n];
    }
  }
  for (size_t n = 0; n < N; ++n) {
    const int t = tracks.query_frame[n];
    const Eigen::Vector3d p = camera_from_world[t] * tracks.point(t, n).cast<double>();
    const Eigen::Vector2d pixel = p.z() > 1e-9 ? camera.intrinsics.Project(p) : Eigen::Vector2d(-1, -1);
    queries[3 * n] = static_cast<float>(pixel.x());
    queries[3 * n + 1] = static_cast<float>(pixel.y());
    queries[3 * n + 2] = static_cast<float>(t);
  }
  const CameraIntrinsics& k = camera.intrinsics;
  const double intrinsics[4] = {k.fx, k.fy, k.cx, k.cy};
  const std::vector<std::pair<std::string, std::string>> entries = {
      {"tracks_XYZ.npy", NpyBytes("<f8", {T, N, 3}, xyz.data(), xyz.size() * 8)},
      {"visibility.npy", NpyBytes("|b1", {T, N}, visibility.data(), visibility.size())},
      {"queries_xyt.npy", NpyBytes("<f4", {N, 3}, queries.data(), queries.size() * 4)},
      {"fx_fy_cx_cy.npy", NpyBytes("<f8", {4}, intrinsics, sizeof(intrinsics))},
      {"extrinsics_w2c.npy", NpyBytes("<f8", {T, 4, 4}, extrinsics.data(), extrinsics.size() * 8)}};
  AtomicFile file(path);
  int error = 0;
  zip_t* archive = zip_open(file.temp_path().c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error);
  if (archive == nullptr) throw InputError(path, "file", "a writable .npz", "cannot create");
  for (const auto& [name, bytes] : entries) {
    zip_source_t* source = zip_source_buffer(archive, bytes.data(), bytes.size(), 0);
    const zip_int64_t index = zip_file_add(archive, name.c_str(), source, ZIP_FL_OVERWRITE);
    if (index < 0) {
      zip_source_free(source);
      zip_discard(archive);
      throw InputError(path, name, "an entry written", zip_strerror(archive));
    }
    zip_set_file_compression(archive, index, ZIP_CM_STORE, 0);
  }
  if (zip_close(archive) != 0) {
    const std::string message = zip_strerror(archive);
    zip_discard(archive);
    throw InputError(path, "file", "a written .npz", message);
  }
  file.Commit();
}

// An npz's fx_fy_cx_cy, when it has one, agrees with the camera's intrinsics: InputError naming both otherwise.
void CheckIntrinsics(const std::map<std::string, NpyArray>& arrays, const std::string& path, const RigCamera& camera) {
  if (!arrays.count("fx_fy_cx_cy")) return;
  const NpyArray& given = Require(arrays, path, "fx_fy_cx_cy", {"<f8", "<f4"}, 1);
  const CameraIntrinsics& k = camera.intrinsics;
  const double expected[4] = {k.fx, k.fy, k.cx, k.cy};
  bool agrees = given.shape == std::vector<size_t>{4};
  for (int i = 0; agrees && i < 4; ++i) {
    agrees = std::abs(Element(given, i) - expected[i]) <= kIntrinsicsTolerance * std::abs(expected[i]);
  }
  if (!agrees) {
    std::string found = given.shape == std::vector<size_t>{4} ? FourNumbers({Element(given, 0), Element(given, 1),
                                                                            Element(given, 2), Element(given, 3)})
                                                              : "shape " + ShapeText(given.shape);
    throw InputError(path, "fx_fy_cx_cy",
                     "camera '" + camera.name + "''s intrinsics " + FourNumbers({k.fx, k.fy, k.cx, k.cy}) +
                         " (within 1 %)", found);
  }
}

Tracks ReadTapvidNpz(const std::string& path, const RigCamera& camera, const std::vector<int64_t>& frame_numbers) {
  const std::map<std::string, NpyArray> arrays = ReadNpz(path);
  const NpyArray& xyz = Require(arrays, path, "tracks_XYZ", {"<f8", "<f4"}, 3);
  const NpyArray& visibility = Require(arrays, path, "visibility", {"|b1", "|u1"}, 2);
  const NpyArray& queries = Require(arrays, path, "queries_xyt", {"<f4", "<f8"}, 2);
  const size_t T = xyz.shape[0], N = xyz.shape[1];
  if (T == 0 || N == 0 || T > kMaxFramesOrPoints || N > kMaxFramesOrPoints) {
    throw InputError(path, "tracks_XYZ", "a shape [T, N, 3] with T and N in [1, " +
                     std::to_string(kMaxFramesOrPoints) + "]", "[" + std::to_string(T) + ", " + std::to_string(N) + ", ...]");
  }
  if (xyz.shape[2] != 3) throw InputError(path, "tracks_XYZ", "shape [T, N, 3]", "last dimension " + std::to_string(xyz.shape[2]));
  if (visibility.shape != std::vector<size_t>{T, N}) {
    throw InputError(path, "visibility", "shape " + ShapeText({T, N}) + " (T, N of tracks_XYZ)", "shape " + ShapeText(visibility.shape));
  }
  if (queries.shape != std::vector<size_t>{N, 3}) {
    throw InputError(path, "queries_xyt", "shape " + ShapeText({N, 3}), "shape " + ShapeText(queries.shape));
  }
  std::vector<int64_t> frames = frame_numbers;
  if (frames.empty()) {  // frame numbers 0 .. T-1
    for (size_t t = 0; t < T; ++t) frames.push_back(static_cast<int64_t>(t));
  }
  if (frames.size() != T) {
    throw InputError(path, "tracks_XYZ", std::to_string(frames.size()) + " frames (as the episode)", std::to_string(T));
  }
  const NpyArray* extrinsics = nullptr;
  if (arrays.count("extrinsics_w2c")) {
    extrinsics = &Require(arrays, path, "extrinsics_w2c", {"<f8", "<f4"}, 3);
    if (extrinsics->shape != std::vector<size_t>{T, 4, 4}) {
      throw InputError(path, "extrinsics_w2c", "shape " + ShapeText({T, 4, 4}), "shape " + ShapeText(extrinsics->shape));
    }
  }
  CheckIntrinsics(arrays, path, camera);
  Tracks tracks = Tracks::Zeros(static_cast<int>(T), static_cast<int>(N));
  tracks.frame_numbers = frames;
  for (size_t t = 0; t < T; ++t) {
    Eigen::Isometry3d world_from_camera = camera.WorldFromCamera(frames[t]);
    if (extrinsics != nullptr) {
      Eigen::Matrix4d m;
      for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = Element(*extrinsics, 16 * t + i);
      RequireRigid(m, path, t);
      world_from_camera = Eigen::Isometry3d(m).inverse();
    }
    for (size_t n = 0; n < N; ++n) {
      const Eigen::Vector3d p(Element(xyz, (t * N + n) * 3), Element(xyz, (t * N + n) * 3 + 1),
                              Element(xyz, (t * N + n) * 3 + 2));
      tracks.point(t, n) = (world_from_camera * p).cast<float>();
      tracks.visible[t * N + n] = Element(visibility, t * N + n) != 0;
    }
  }
  for (size_t n = 0; n < N; ++n) {
    const double t = Element(queries, 3 * n + 2);
    if (!(t >= 0 && t < T)) throw InputError(path, "queries_xyt", "frame indices t in [0, T)", std::to_string(t));
    tracks.query_frame[n] = static_cast<int32_t>(t);
  }
  tracks.Check(path);
  return tracks;
}

}  // namespace p4d

#include "tracks/tracks_io.h"

#include <cstring>
#include <filesystem>
#include <memory>

#include <H5Cpp.h>

#include "core/error.h"
#include "tracks/h5_output.h"

namespace p4d {
namespace {


// A list of strings, variable or fixed length, ASCII or UTF-8 (h5py writes Python str as variable-length UTF-8).
std::vector<std::string> ReadStrings(const H5::Attribute& attribute) {
  const H5::StrType file_type = attribute.getStrType();
  hsize_t count = 0;
  attribute.getSpace().getSimpleExtentDims(&count);
  std::vector<std::string> strings;
  if (file_type.isVariableStr()) {
    H5::StrType memory_type(H5::PredType::C_S1, H5T_VARIABLE);
    memory_type.setCset(file_type.getCset());
    std::vector<char*> values(count, nullptr);
    attribute.read(memory_type, values.data());
    for (char* value : values) {
      strings.emplace_back(value != nullptr ? value : "");
      free(value);
    }
  } else {
    const size_t size = file_type.getSize();
    std::vector<char> buffer(size * count);
    attribute.read(file_type, buffer.data());
    for (hsize_t i = 0; i < count; ++i) {
      const char* value = buffer.data() + i * size;
      strings.emplace_back(value, strnlen(value, size));
    }
  }
  return strings;
}

std::string ShapeText(const std::vector<hsize_t>& dims) {
  std::string text = "[";
  for (size_t i = 0; i < dims.size(); ++i) text += (i ? ", " : "") + std::to_string(dims[i]);
  return text + "]";
}

class Reader {
 public:
  Reader(const std::string& path, H5::H5File& file) : path_(path), file_(file) {}

  bool Has(const char* name) const { return H5Lexists(file_.getId(), name, H5P_DEFAULT) > 0; }

  // 2^31 values: 2^31 / 3 point coordinates, e.g. 100k points x 7000 frames (8.6 GB as float).
  static constexpr hsize_t kMaxDatasetValues = hsize_t{1} << 31;
  // Datasets up to this size are read whatever they store; larger ones need stored bytes of at least their size
  // over kMaxCompressionRatio.
  static constexpr hsize_t kFreeBytes = hsize_t{1} << 20;
  static constexpr hsize_t kMaxCompressionRatio = 1100;

  // Reads dataset `name`, which must have class `type_class` and the given shape (-1 = any extent, returned in dims).
  template <typename T>
  std::vector<T> Read(const char* name, H5T_class_t type_class, const H5::PredType& memory_type,
                      std::vector<hsize_t>* dims, size_t rank) const {
    if (!Has(name)) throw InputError(path_, name, "a dataset", "none");
    H5::DataSet dataset = file_.openDataSet(name);
    if (dataset.getTypeClass() != type_class) {
      throw InputError(path_, name, type_class == H5T_FLOAT ? "a floating-point dataset" : "an integer dataset",
                       "another element type");
    }
    H5::DataSpace space = dataset.getSpace();
    const int actual_rank = space.getSimpleExtentNdims();
    dims->assign(actual_rank, 0);
    space.getSimpleExtentDims(dims->data());
    if (static_cast<size_t>(actual_rank) != rank) {
      throw InputError(path_, name, "a " + std::to_string(rank) + "-dimensional dataset", "shape " + ShapeText(*dims));
    }
    // The declared size is checked before anything is allocated (a small file can declare a huge dataset).
    hsize_t total = 1;
    for (hsize_t d : *dims) {
      if (d != 0 && total > kMaxDatasetValues / d) {
        throw InputError(path_, name, "at most " + std::to_string(kMaxDatasetValues) + " values (tracks of T x N)",
                         "shape " + ShapeText(*dims));
      }
      total *= d;
    }
    // And against the bytes the file stores for it: a written dataset holds its data, compressed at most
    // kMaxCompressionRatio times (deflate's bound is ~1032); an unwritten one (fill values) is not a tracks file.
    const hsize_t bytes = total * sizeof(T), stored = H5Dget_storage_size(dataset.getId());
    if (bytes > kFreeBytes && bytes / kMaxCompressionRatio > stored) {
      throw InputError(path_, name, "data stored for its shape (compressed at most " +
                       std::to_string(kMaxCompressionRatio) + " times)",
                       "shape " + ShapeText(*dims) + " with " + std::to_string(stored) + " bytes stored");
    }
    std::vector<T> data(total);
    if (total > 0) dataset.read(data.data(), memory_type);
    return data;
  }

  std::string StringAttribute(const char* name, bool required) const {
    if (!file_.attrExists(name)) {
      if (required) throw InputError(path_, std::string("attribute ") + name, "a string attribute", "none");
      return "";
    }
    H5::Attribute attribute = file_.openAttribute(name);
    if (attribute.getTypeClass() != H5T_STRING) {
      throw InputError(path_, std::string("attribute ") + name, "a string", "another type");
    }
    std::string value;
    attribute.read(attribute.getStrType(), value);
    return value;
  }

  void RequireDims(const char* name, const std::vector<hsize_t>& dims, const std::vector<hsize_t>& expected) const {
    if (dims != expected) throw InputError(path_, name, "shape " + ShapeText(expected), "shape " + ShapeText(dims));
  }

 private:
  const std::string& path_;
  H5::H5File& file_;
};

}  // namespace

void WriteTracks(const Tracks& tracks, const std::string& path) {
  tracks.Check(path);
  H5Output file(path);
  const hsize_t t = tracks.num_frames, n = tracks.num_points;
  file.WriteDataset("points", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, tracks.points.data(), {t, n, 3}, true);
  file.WriteDataset("visible", H5T_STD_U8LE, H5T_NATIVE_UINT8, tracks.visible.data(), {t, n}, true);
  file.WriteDataset("query_frame", H5T_STD_I32LE, H5T_NATIVE_INT32, tracks.query_frame.data(), {n}, true);
  file.WriteDataset("label", H5T_STD_U8LE, H5T_NATIVE_UINT8, tracks.label.data(), {n}, true);
  if (!tracks.camera_names.empty()) {
    const hsize_t c = tracks.camera_names.size();
    file.WriteDataset("visible_per_camera", H5T_STD_U8LE, H5T_NATIVE_UINT8, tracks.visible_per_camera.data(),
                      {c, t, n}, true);
    file.WriteStringListAttribute("visible_per_camera", "camera_names", tracks.camera_names);
  }
  if (!tracks.frame_numbers.empty()) {
    file.WriteDataset("frame_numbers", H5T_STD_I64LE, H5T_NATIVE_INT64, tracks.frame_numbers.data(), {t}, true);
  }
  if (!tracks.timestamps_s.empty()) {
    file.WriteDataset("timestamps_s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, tracks.timestamps_s.data(), {t}, true);
  }
  file.WriteIntAttribute("format_version", kTracksFormatVersion);
  file.WriteStringAttribute("tool_version", tracks.metadata.tool_version);
  file.WriteStringAttribute("command_line", tracks.metadata.command_line);
  file.WriteStringAttribute("options_json", tracks.metadata.options_json);
  file.WriteStringAttribute("rig_yaml", tracks.metadata.rig_yaml);
  file.WriteStringAttribute("episode", tracks.metadata.episode);
  file.WriteStringAttribute("hidden_positions", tracks.metadata.hidden_positions_exact ? "exact" : "estimated");
  file.Commit();
}

Tracks ReadTracks(const std::string& path) {
  H5::Exception::dontPrint();
  if (!std::filesystem::is_regular_file(path)) throw InputError(path, "file", "an existing tracks file", "no such file");
  if (H5::H5File::isHdf5(path) <= 0) throw InputError(path, "file", "an HDF5 tracks file", "not an HDF5 file");
  Tracks tracks;
  try {
    std::unique_ptr<H5::H5File> opened;
    try {
      opened = std::make_unique<H5::H5File>(path, H5F_ACC_RDONLY);
    } catch (const H5::Exception&) {
      throw InputError(path, "file", "an HDF5 tracks file", "a truncated or corrupt HDF5 file (the library cannot open it)");
    }
    H5::H5File& file = *opened;
    const Reader reader(path, file);
    if (!file.attrExists("format_version")) {
      throw InputError(path, "attribute format_version", "an integer attribute", "none");
    }
    int version = 0;
    const H5::Attribute version_attribute = file.openAttribute("format_version");
    if (version_attribute.getTypeClass() != H5T_INTEGER) {
      throw InputError(path, "attribute format_version", "an integer attribute",
                       version_attribute.getTypeClass() == H5T_STRING ? "a string" : "another type");
    }
    version_attribute.read(H5::PredType::NATIVE_INT, &version);
    if (version != kTracksFormatVersion) {
      throw InputError(path, "attribute format_version", std::to_string(kTracksFormatVersion), std::to_string(version));
    }
    std::vector<hsize_t> dims;
    tracks.points = reader.Read<float>("points", H5T_FLOAT, H5::PredType::NATIVE_FLOAT, &dims, 3);
    if (dims[2] != 3) throw InputError(path, "points", "shape [T, N, 3]", "shape " + ShapeText(dims));
    const hsize_t t = dims[0], n = dims[1];
    tracks.num_frames = static_cast<int>(t);
    tracks.num_points = static_cast<int>(n);
    tracks.visible = reader.Read<uint8_t>("visible", H5T_INTEGER, H5::PredType::NATIVE_UINT8, &dims, 2);
    reader.RequireDims("visible", dims, {t, n});
    tracks.query_frame = reader.Read<int32_t>("query_frame", H5T_INTEGER, H5::PredType::NATIVE_INT32, &dims, 1);
    reader.RequireDims("query_frame", dims, {n});
    tracks.label = reader.Read<uint8_t>("label", H5T_INTEGER, H5::PredType::NATIVE_UINT8, &dims, 1);
    reader.RequireDims("label", dims, {n});
    if (reader.Has("visible_per_camera")) {
      tracks.visible_per_camera =
          reader.Read<uint8_t>("visible_per_camera", H5T_INTEGER, H5::PredType::NATIVE_UINT8, &dims, 3);
      H5::DataSet dataset = file.openDataSet("visible_per_camera");
      if (!dataset.attrExists("camera_names")) {
        throw InputError(path, "visible_per_camera", "an attribute camera_names", "none");
      }
      tracks.camera_names = ReadStrings(dataset.openAttribute("camera_names"));
      reader.RequireDims("visible_per_camera", dims, {tracks.camera_names.size(), t, n});
    }
    if (reader.Has("frame_numbers")) {
      tracks.frame_numbers = reader.Read<int64_t>("frame_numbers", H5T_INTEGER, H5::PredType::NATIVE_INT64, &dims, 1);
      reader.RequireDims("frame_numbers", dims, {t});
    }
    if (reader.Has("timestamps_s")) {
      tracks.timestamps_s = reader.Read<double>("timestamps_s", H5T_FLOAT, H5::PredType::NATIVE_DOUBLE, &dims, 1);
      reader.RequireDims("timestamps_s", dims, {t});
    }
    tracks.metadata.tool_version = reader.StringAttribute("tool_version", false);
    tracks.metadata.command_line = reader.StringAttribute("command_line", false);
    tracks.metadata.options_json = reader.StringAttribute("options_json", false);
    tracks.metadata.rig_yaml = reader.StringAttribute("rig_yaml", false);
    tracks.metadata.episode = reader.StringAttribute("episode", false);
    const std::string hidden_positions = reader.StringAttribute("hidden_positions", false);
    if (!hidden_positions.empty() && hidden_positions != "exact" && hidden_positions != "estimated") {
      throw InputError(path, "hidden_positions", "exact or estimated", "'" + hidden_positions + "'");
    }
    tracks.metadata.hidden_positions_exact = hidden_positions == "exact";
  } catch (const H5::Exception& e) {
    throw InputError(path, "HDF5", "a readable tracks file", e.getDetailMsg());
  }
  tracks.Check(path);
  return tracks;
}

void GatherTracksFiles(const std::vector<std::pair<std::string, std::string>>& groups, const std::string& path) {
  H5Output file(path);
  const hid_t intermediate = H5Pcreate(H5P_LINK_CREATE);
  file.Check(intermediate, "link properties");
  H5Pset_create_intermediate_group(intermediate, 1);
  for (const auto& [group, source_path] : groups) {
    const hid_t source = H5Fopen(source_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (source < 0) {
      const std::string reason = Hdf5ErrorReason();
      H5Pclose(intermediate);
      throw InputError(source_path, "HDF5", "a readable tracks file", reason);
    }
    // The source's root group, its datasets and attributes, becomes `group`.
    const herr_t copied = H5Ocopy(source, "/", file.file(), group.c_str(), H5P_DEFAULT, intermediate);
    const std::string reason = copied < 0 ? Hdf5ErrorReason() : "";
    H5Fclose(source);
    if (copied < 0) {
      H5Pclose(intermediate);
      throw InputError(source_path, "HDF5", "a tracks file copied into " + path, reason);
    }
  }
  H5Pclose(intermediate);
  file.Commit();
}

}  // namespace p4d

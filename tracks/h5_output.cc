#include "tracks/h5_output.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"

namespace p4d {
namespace {

constexpr hsize_t kChunkValues = hsize_t{1} << 18;  // about 1 MB of floats per chunk
constexpr unsigned kDeflateLevel = 4;
constexpr size_t kMemoryIncrementBytes = size_t{1} << 20;  // the in-memory file grows by this much at a time

// An HDF5 identifier closed when the holder goes (errors ignored: an exception is on its way); Close() closes it
// first where the error matters.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  hid_t get() const { return id_; }
  herr_t Close() {
    const hid_t id = id_;
    id_ = -1;
    return close_(id);
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

struct Reason {
  std::string system;     // strerror of the errno a failed file operation recorded
  std::string innermost;  // the description of the innermost error
};

herr_t CollectReason(unsigned depth, const H5E_error2_t* error, void* data) {
  Reason* reason = static_cast<Reason*>(data);
  const std::string description = error->desc != nullptr ? error->desc : "";
  if (depth == 0) reason->innermost = description;
  static const std::string kErrno = "errno = ";
  const size_t at = description.find(kErrno);
  if (reason->system.empty() && at != std::string::npos) {
    const int number = std::atoi(description.c_str() + at + kErrno.size());
    if (number > 0) reason->system = std::strerror(number);
  }
  return 0;
}

}  // namespace

std::string Hdf5ErrorReason() {
  Reason reason;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, CollectReason, &reason);
  if (!reason.system.empty()) return reason.system;
  return reason.innermost.empty() ? "an HDF5 error" : reason.innermost;
}

H5Output::H5Output(const std::string& path) : path_(path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // library code never prints
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code error;
  if (!parent.empty() && !std::filesystem::is_directory(parent, error)) {
    throw InputError(path, "output directory", "an existing directory", "'" + parent.string() + "' missing");
  }
  const Id access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  Check(access.get(), "file access");
  Check(H5Pset_fapl_core(access.get(), kMemoryIncrementBytes, false), "file access");
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get());
  Check(file_, "file");
}

H5Output::~H5Output() {
  if (file_ >= 0) H5Fclose(file_);
}

void H5Output::Check(int64_t status, const char* what) const {
  if (status >= 0) return;
  const std::string reason = Hdf5ErrorReason();
  throw InputError(path_, std::string("HDF5 ") + what, "a writable HDF5 file", reason);
}

void H5Output::WriteDataset(const char* name, hid_t file_type, hid_t memory_type, const void* data,
                            const std::vector<hsize_t>& dims, bool compress, hid_t parent) {
  const Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Check(space.get(), name);
  const Id properties(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  Check(properties.get(), name);
  Check(H5Pset_obj_track_times(properties.get(), false), name);
  hsize_t total = 1;
  for (const hsize_t d : dims) total *= d;
  if (compress && total > kCompressAboveValues && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
    // Chunks of whole rows of the first axis, compressed: h5py reads them transparently.
    std::vector<hsize_t> chunk = dims;
    const hsize_t per_row = total / dims[0];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], kChunkValues / std::max<hsize_t>(1, per_row)));
    Check(H5Pset_chunk(properties.get(), static_cast<int>(chunk.size()), chunk.data()), name);
    Check(H5Pset_shuffle(properties.get()), name);
    Check(H5Pset_deflate(properties.get(), kDeflateLevel), name);
  }
  Id dataset(H5Dcreate2(parent > 0 ? parent : file_, name, file_type, space.get(), H5P_DEFAULT, properties.get(),
                        H5P_DEFAULT),
             H5Dclose);
  Check(dataset.get(), name);
  if (total > 0) Check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
  Check(dataset.Close(), name);
}

void H5Output::WriteStringAttribute(const char* name, const std::string& value, hid_t object) {
  const Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  Check(type.get(), name);
  Check(H5Tset_size(type.get(), H5T_VARIABLE), name);
  const Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Check(space.get(), name);
  Id attribute(H5Acreate2(object > 0 ? object : file_, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
               H5Aclose);
  Check(attribute.get(), name);
  const char* text = value.c_str();
  Check(H5Awrite(attribute.get(), type.get(), &text), name);
  Check(attribute.Close(), name);
}

void H5Output::WriteStringListAttribute(const char* dataset_name, const char* name,
                                        const std::vector<std::string>& values) {
  Id dataset(H5Dopen2(file_, dataset_name, H5P_DEFAULT), H5Dclose);
  Check(dataset.get(), dataset_name);
  const Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  Check(type.get(), name);
  Check(H5Tset_size(type.get(), H5T_VARIABLE), name);
  const hsize_t count = values.size();
  const Id space(H5Screate_simple(1, &count, nullptr), H5Sclose);
  Check(space.get(), name);
  Id attribute(H5Acreate2(dataset.get(), name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  Check(attribute.get(), name);
  std::vector<const char*> texts;
  for (const std::string& value : values) texts.push_back(value.c_str());
  Check(H5Awrite(attribute.get(), type.get(), texts.data()), name);
  Check(attribute.Close(), name);
  Check(dataset.Close(), dataset_name);
}

void H5Output::WriteIntAttribute(const char* name, int value) {
  const Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Check(space.get(), name);
  Id attribute(H5Acreate2(file_, name, H5T_STD_I32LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  Check(attribute.get(), name);
  Check(H5Awrite(attribute.get(), H5T_NATIVE_INT, &value), name);
  Check(attribute.Close(), name);
}

void H5Output::Commit() {
  Check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "file");  // the image of a flushed file: every object written out
  const ssize_t size = H5Fget_file_image(file_, nullptr, 0);
  Check(size, "file image");
  std::string image(static_cast<size_t>(size), '\0');
  Check(H5Fget_file_image(file_, image.data(), image.size()), "file image");
  const hid_t file = file_;
  file_ = -1;
  Check(H5Fclose(file), "file");
  WriteFileAtomically(path_, image);
}

}  // namespace p4d

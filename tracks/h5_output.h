// Writing an HDF5 output file (tracks files, training windows) through HDF5's C API.
//
// HDF5 builds the file in memory (its core driver, no backing store); Commit() writes the finished image with
// WriteFileAtomically: under a temporary name, renamed when complete. HDF5 itself never writes to the disk, so a full
// disk is an InputError of that one write naming the file and the system's reason ("No space left on device") —
// not errors of HDF5's closes, which the C++ API reports on stderr from its destructors ("DataSet::~DataSet -
// H5Dclose failed") while the file is renamed into place anyway, and after which HDF5 1.10 crashes at exit. Every
// HDF5 call is checked; HDF5's own error printing is off (library code never prints). One writer per file.
#pragma once

#include <string>
#include <vector>

#include <hdf5.h>

namespace p4d {

class H5Output {
 public:
  // Creates the file in memory; InputError naming `path` when its folder does not exist.
  explicit H5Output(const std::string& path);
  ~H5Output();  // an uncommitted file is dropped
  H5Output(const H5Output&) = delete;
  H5Output& operator=(const H5Output&) = delete;

  hid_t file() const { return file_; }

  // Dataset `name` (under `parent`, the file when 0) of `file_type` and shape `dims`, from `data` in `memory_type`.
  // `compress`: chunks of whole rows of the first axis, shuffled and deflated, when the dataset is larger than
  // kCompressAboveValues and deflate is available. No timestamps: the same data gives the same bytes.
  void WriteDataset(const char* name, hid_t file_type, hid_t memory_type, const void* data,
                    const std::vector<hsize_t>& dims, bool compress, hid_t parent = 0);
  // A scalar variable-length string attribute of `object` (the file when 0).
  void WriteStringAttribute(const char* name, const std::string& value, hid_t object = 0);
  // A list of variable-length strings as attribute `name` of dataset `dataset`.
  void WriteStringListAttribute(const char* dataset, const char* name, const std::vector<std::string>& values);
  // A scalar 32-bit integer attribute of the file.
  void WriteIntAttribute(const char* name, int value);

  // Writes the file's image to the final path (atomically) and closes it.
  void Commit();

  // Throws InputError for a failed HDF5 call (`status` < 0) of `what`, with the system's reason when the error stack
  // holds one. To be called right after the call: the next HDF5 call clears the stack.
  void Check(int64_t status, const char* what) const;

  static constexpr size_t kCompressAboveValues = 4096;

 private:
  std::string path_;
  hid_t file_ = -1;
};

// The reason of the HDF5 error on the stack now: the system's message where a file operation failed ("No space left
// on device"), else the innermost description.
std::string Hdf5ErrorReason();

}  // namespace p4d

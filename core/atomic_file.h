// Writing outputs atomically: nothing half-written is ever left under the final name.
//
// An AtomicFile hands out a temporary path next to the final one ("<name>.tmp.<host>.<pid>", <name> cut so that
// the whole stays within 255 bytes). The writer fills the temporary file by any means (std::ofstream, the HDF5
// library, OpenCV), then calls Commit(), which renames it to the final path. If Commit() is never reached (an
// exception, a crash in a later step) the destructor removes the temporary file, so an interrupted run leaves
// either the complete old output or nothing. A process killed with -9 cannot clean up: the next AtomicFile of the
// same path removes the temporary files of this host's processes that are gone.
#pragma once

#include <string>

namespace p4d {

class AtomicFile {
 public:
  // Throws InputError when the parent directory of `final_path` does not exist.
  explicit AtomicFile(std::string final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Where to write. Stable for the lifetime of the object.
  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }

  // Renames the temporary file to the final path (replacing any old file). Throws InputError when the
  // temporary file does not exist or the rename fails.
  void Commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
};

// "<name>.tmp.<host>.": the start of the temporary names of `final_path` on this host (for temporary folders
// written the same way).
std::string TemporaryPrefix(const std::string& final_path);

// Removes the temporary files or folders of `final_path` left by this host's processes that are gone.
void RemoveStaleTemporaries(const std::string& final_path);

// Writes `contents` to `path` atomically.
void WriteFileAtomically(const std::string& path, const std::string& contents);

// Reads a whole file; throws InputError naming the path when it cannot be read.
std::string ReadFileToString(const std::string& path);

}  // namespace p4d

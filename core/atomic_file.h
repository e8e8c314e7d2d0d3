// Writing outputs atomically: nothing half-written is ever left under the final name.
//
// An AtomicFile hands out a temporary path next to the final one ("<name>.tmp.<host>.<pid>", <name> cut so that
// the whole stays within 255 bytes). The writer fills the temporary file by any means (std::ofstream, the HDF5
// library, OpenCV), then calls Commit(), which renames it to the final path. If Commit() is never reached (an
// exception, a crash in a later step) the destructor removes the temporary file, so an interrupted run leaves
// either the complete old output or nothing. A process killed with -9 cannot clean up: the next AtomicFile of the
// same path removes the temporary files of this host's processes that are gone.
//
// A command's outputs as a whole: while an OutputRun is alive (the CLI holds one around each command), every commit
// and every folder made by CreateOutputFolders is recorded, and a run that fails (the OutputRun destroyed without
// Keep(), e.g. by an exception) undoes them: the files it created are removed, the files it replaced are put back,
// the folders it created are removed with what they hold. A failed command leaves the folders as it found them;
// a command killed with -9 leaves complete files only (what a resumed run keeps).
#pragma once

#include <string>

namespace p4d {

class AtomicFile {
 public:
  // Throws InputError when the parent directory of `final_path` does not exist. `temp_extension` ends the temporary
  // name (".mp4": for libraries that choose the format by the name).
  explicit AtomicFile(std::string final_path, const std::string& temp_extension = "");
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Where to write. Stable for the lifetime of the object.
  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }

  // Renames the temporary file to the final path (replacing any old file; recorded by the OutputRun, if any).
  // Throws InputError when the temporary file does not exist or the rename fails.
  void Commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
};

// The record of one run's outputs (see the top of this file). At most one is alive at a time; without one, commits
// are final at once (library use, unit tests). A process that ends by exit() during a run keeps its outputs.
class OutputRun {
 public:
  OutputRun();
  // Undoes the run's outputs unless Keep() was called. Never throws: what cannot be undone is left.
  ~OutputRun();
  OutputRun(const OutputRun&) = delete;
  OutputRun& operator=(const OutputRun&) = delete;

  // The run succeeded: its outputs stay (the copies of the files it replaced are removed).
  void Keep();
};

// In a child made by fork() (without exec) that will run a command of its own: forgets the parent's OutputRun,
// if one was alive, without undoing or keeping anything of it (the parent still owns it).
void ForgetOutputRunInChild();

// std::filesystem::create_directories, recording the outermost folder it created in the OutputRun (removed, with
// what it holds, when the run fails).
void CreateOutputFolders(const std::string& path);

// Renames the complete folder `staging` to `final_path` (which must not exist, or be an empty folder), recorded in
// the OutputRun like a created folder.
void CommitFolder(const std::string& staging, const std::string& final_path);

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

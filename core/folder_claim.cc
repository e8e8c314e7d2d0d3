#include "core/folder_claim.h"

#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"

namespace p4d {
namespace fs = std::filesystem;

MarkerState ReadMarker(const std::string& marker_path, const std::string& fingerprint) {
  if (!fs::exists(marker_path)) return MarkerState::kAbsent;
  return ReadFileToString(marker_path) == fingerprint ? MarkerState::kSame : MarkerState::kOther;
}

void ClaimFolder(const std::string& folder, const std::string& marker_name, const std::string& fingerprint,
                 const std::string& other_contents, const std::string& own_contents) {
  const std::string marker = (fs::path(folder) / marker_name).string();
  RemoveStaleTemporaries(marker);
  switch (ReadMarker(marker, fingerprint)) {
    case MarkerState::kSame:
      return;
    case MarkerState::kOther:
      throw InputError(folder + ": holds " + other_contents + " (" + marker + "); remove the folder or choose another");
    case MarkerState::kAbsent:
      if (!fs::is_empty(folder)) {
        throw InputError(folder + ": not empty and not " + own_contents + "; choose an empty or new folder");
      }
      WriteFileAtomically(marker, fingerprint);
  }
}

}  // namespace p4d

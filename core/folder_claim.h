// Resumable output folders claimed by a marker file: the marker holds the fingerprint of what the folder is made
// from (inputs, options), so that a run started again with the same one completes the folder and a run with
// another is refused rather than mixing outputs (p4d simulate render, p4d annotate; p4d import rosbag).
#pragma once

#include <string>

namespace p4d {

enum class MarkerState {
  kAbsent,  // no marker file
  kSame,    // it holds the fingerprint
  kOther,   // it holds another
};

// What the marker file at marker_path says of a run with `fingerprint`.
MarkerState ReadMarker(const std::string& marker_path, const std::string& fingerprint);

// Claims the existing folder `folder` for a run with `fingerprint` by its marker file `marker_name`. What a run
// killed while writing the marker left (its temporary file) is removed first: the folder counts as empty then.
// A marker with the fingerprint resumes the folder; without a marker, an empty folder gets one (written
// atomically). Throws InputError "<folder>: holds <other_contents> (<marker>); remove the folder or choose another"
// for a marker of another fingerprint, "<folder>: not empty and not <own_contents>; choose an empty or new folder"
// for files without a marker.
void ClaimFolder(const std::string& folder, const std::string& marker_name, const std::string& fingerprint,
                 const std::string& other_contents, const std::string& own_contents);

}  // namespace p4d

// Internal to calib/: libapriltag families by name. Included by .cc files only (apriltag.h stays out of the
// public headers).
#pragma once

#include <memory>
#include <string>

#include <apriltag/apriltag.h>

namespace p4d {

using TagFamilyPtr = std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)>;

bool IsSupportedTagFamily(const std::string& name);
// "one of tag36h11, tag25h9, tag16h5, tagStandard41h12" (for error messages).
std::string SupportedTagFamilies();
// Number of codes (ids) of the family.
int TagFamilyCodes(const std::string& name);
// The family, destroyed with its own destructor. P4D_CHECK fails for unsupported names (check them first).
// border_bits > 1: the same codes with a black border that many bits wide (Kalibr's AprilGrid tags: 2), the data
// bits moved inwards by as many bits.
TagFamilyPtr CreateTagFamily(const std::string& name, int border_bits = 1);

}  // namespace p4d

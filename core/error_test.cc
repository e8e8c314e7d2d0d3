#include "core/error.h"

#include <gtest/gtest.h>

namespace p4d {
namespace {

TEST(InputError, NamesFileFieldExpectedAndFound) {
  const InputError error("rig.yaml", "cameras[0].fx", "a positive focal length", "-3");
  EXPECT_STREQ(error.what(), "rig.yaml: cameras[0].fx: expected a positive focal length, found -3");
}

TEST(CheckOption, ThrowsNamingStructFieldValueAndRule) {
  try {
    CheckOption(false, "TrackOptions", "max_fb_error_px", -1, "must be > 0");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "TrackOptions.max_fb_error_px = -1 (must be > 0)");
  }
  EXPECT_NO_THROW(CheckOption(true, "TrackOptions", "max_fb_error_px", 1, "must be > 0"));
}

TEST(P4dCheck, ThrowsInternalErrorWithCondition) {
  try {
    P4D_CHECK(1 + 1 == 3, "arithmetic");
    FAIL() << "no exception";
  } catch (const InternalError& e) {
    EXPECT_NE(std::string(e.what()).find("1 + 1 == 3: arithmetic"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace p4d

#include "geometry/masks_file.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {

namespace fs = std::filesystem;

std::string Written(const fs::path& path, const std::string& text) {
  testing::WriteText(path, text);
  return path.string();
}

TEST(MasksFile, WritesWhatItReadsBack) {
  const fs::path dir = testing::TempDir();
  MasksFile masks;
  masks.comment = "a test";
  MaskValueInfo arm;
  arm.value = 2;
  arm.label = MaskLabel::kRobot;
  arm.body = "arm";
  masks.values.push_back(arm);
  MaskValueInfo box;
  box.value = 5;
  box.rigid = false;
  box.first_frame = 3;
  box.pixels = 1234;
  box.rigid_overlap = 0.56789;
  masks.values.push_back(box);
  const std::string path = (dir / "masks.yaml").string();
  WriteMasksFile(masks, path);
  EXPECT_EQ(ReadFileToString(path),
            "# a test\nformat_version: 1\nvalues:\n  - {value: 2, body: arm, label: robot}\n"
            "  - {value: 5, label: object, rigid: false, first_frame: 3, pixels: 1234, rigid_overlap: 0.568}\n");
  const MasksFile read = ReadMasksFile(path);
  ASSERT_EQ(read.values.size(), 2u);
  EXPECT_EQ(read.values[0].label, MaskLabel::kRobot);
  EXPECT_EQ(read.values[0].body, "arm");
  EXPECT_TRUE(read.values[0].is_rigid());
  EXPECT_FALSE(read.values[1].is_rigid());
  EXPECT_EQ(*read.values[1].pixels, 1234);
  EXPECT_NEAR(*read.values[1].rigid_overlap, 0.568, 1e-12);
  ASSERT_NE(read.Find(5), nullptr);
  EXPECT_EQ(read.Find(5)->first_frame, 3);
  EXPECT_EQ(read.Find(7), nullptr);
}

TEST(MasksFile, BadFilesAreInputErrorsNamingFieldAndLine) {
  const fs::path dir = testing::TempDir();
  const fs::path p = dir / "masks.yaml";
  EXPECT_INPUT_ERROR(ReadMasksFile(Written(p, "values: []\n")),
                     "masks.yaml: format_version: expected 1, found nothing (field missing)");
  EXPECT_INPUT_ERROR(ReadMasksFile(Written(p, "format_version: 2\nvalues: []\n")),
                     "format_version: expected 1, found '2'");
  EXPECT_INPUT_ERROR(ReadMasksFile(Written(p, "format_version: 1\n")), "values: expected a list");
  EXPECT_INPUT_ERROR(
      ReadMasksFile(Written(p, "format_version: 1\nvalues:\n  - {value: 1, label: robot}\n  - {value: 2, label: "
                                 "objetc}\n")),
      "values[1].label (line 4): expected robot or object, found 'objetc'");
  EXPECT_INPUT_ERROR(ReadMasksFile(Written(p, "format_version: 1\nvalues:\n  - {value: 0, label: robot}\n")),
                     "values[0].value (line 3): expected a mask value in [1, 65535], found 0");
  EXPECT_INPUT_ERROR(
      ReadMasksFile(Written(p, "format_version: 1\nvalues:\n  - {value: 1, label: robot}\n  - {value: 1, label: "
                                 "object}\n")),
      "values[1].value (line 4): expected each mask value listed once, found 1 again");
  EXPECT_INPUT_ERROR(ReadMasksFile(Written(p, "format_version: 1\nvalues:\n  - {value: 1}\n")),
                     "values[0].label: expected a value, found nothing (field missing)");
}

TEST(MasksFile, TheBundledSamplesRead) {
  const MasksFile pick = ReadMasksFile("samples/tabletop_pick/masks.yaml");
  ASSERT_NE(pick.Find(10), nullptr);
  EXPECT_EQ(pick.Find(10)->body, "cube");
  EXPECT_EQ(pick.Find(10)->label, MaskLabel::kObject);
  EXPECT_EQ(pick.Find(2)->label, MaskLabel::kRobot);
}

}  // namespace
}  // namespace p4d

#include "core/options.h"
#include "core/options_json.h"

#include <gtest/gtest.h>

#include "core/test_util.h"

namespace p4d {
namespace {

enum class Mode { kA, kB };

// An options struct as the stages declare them.
struct TestOptions {
  int count = 3;
  double share = 0.5;
  std::vector<int> frames = {0, 4};
  Mode mode = Mode::kA;
  bool on = true;

  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"count", &count, "A count, [1, 10000000]", Between(1, 10000000)});
    visit(Field<double>{"share", &share, "A share, (0, 1]", AboveUpTo(0, 1)});
    visit(Field<std::vector<int>>{"frames", &frames, "Frames, >= 0", AtLeast(0)});
    visit(EnumField<Mode>{"mode", &mode, "A choice", {{"a", Mode::kA}, {"b", Mode::kB}}});
    visit(Field<bool>{"on", &on, "A switch"});
  }
};

TEST(Options, RangesSayTheirRule) {
  EXPECT_EQ(Between(1, 10000000).Rule(), "must be in [1, 10000000]");
  EXPECT_EQ(AboveUpTo(0, 240).Rule(), "must be in (0, 240]");
  EXPECT_EQ(Inside(0.002, 0.5).Rule(), "must be in (0.002, 0.5)");
  EXPECT_EQ(AtLeast(0, "0 = off").Rule(), "must be >= 0 (0 = off)");
  EXPECT_EQ(Above(0).Rule(), "must be > 0");
  EXPECT_TRUE(AboveUpTo(0, 1).Contains(1));
  EXPECT_FALSE(AboveUpTo(0, 1).Contains(0));
}

TEST(Options, CheckFieldsNamesTheStructTheFieldAndTheRule) {
  TestOptions options;
  EXPECT_NO_THROW(CheckFields(options, "TestOptions"));
  options.count = 0;
  EXPECT_INPUT_ERROR(CheckFields(options, "TestOptions"), "TestOptions.count = 0 (must be in [1, 10000000])");
  options = {};
  options.share = 0;
  EXPECT_INPUT_ERROR(CheckFields(options, "TestOptions"), "TestOptions.share = 0 (must be in (0, 1])");
  options = {};
  options.frames = {3, -1};
  EXPECT_INPUT_ERROR(CheckFields(options, "TestOptions"), "TestOptions.frames = -1 (must be >= 0)");
}

TEST(Options, EnumsWriteTheirChoicesNames) {
  const std::vector<Choice<Mode>> choices = {{"a", Mode::kA}, {"b", Mode::kB}};
  EXPECT_STREQ(ChoiceName(choices, Mode::kB), "b");
}

TEST(OptionsJson, WritesEveryFieldEnumsByNameAndPrefixesAClash) {
  TestOptions options;
  options.mode = Mode::kB;
  const nlohmann::json json = OptionsJson(options);
  EXPECT_EQ(json, nlohmann::json({{"count", 3}, {"share", 0.5}, {"frames", {0, 4}}, {"mode", "b"}, {"on", true}}));
  nlohmann::json both = {{"count", 7}};
  AddOptionsJson(options, &both, "other_");
  EXPECT_EQ(both["count"], 7);
  EXPECT_EQ(both["other_count"], 3);
  EXPECT_EQ(both["mode"], "b");
}

}  // namespace
}  // namespace p4d

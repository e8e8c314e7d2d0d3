#include "calib/apriltag_family.h"

#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include "core/error.h"

namespace p4d {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

constexpr FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
};

const FamilyEntry* Find(const std::string& name) {
  for (const FamilyEntry& entry : kFamilies) {
    if (name == entry.name) return &entry;
  }
  return nullptr;
}

}  // namespace

bool IsSupportedTagFamily(const std::string& name) { return Find(name) != nullptr; }

std::string SupportedTagFamilies() {
  std::string names = "one of";
  for (const FamilyEntry& entry : kFamilies) names += std::string(" ") + entry.name;
  return names;
}

int TagFamilyCodes(const std::string& name) { return static_cast<int>(CreateTagFamily(name)->ncodes); }

TagFamilyPtr CreateTagFamily(const std::string& name, int border_bits) {
  const FamilyEntry* entry = Find(name);
  P4D_CHECK(entry != nullptr, "unsupported tag family " + name);
  P4D_CHECK(border_bits >= 1, "a tag border is at least one bit wide");
  TagFamilyPtr family(entry->create(), entry->destroy);
  const int extra = border_bits - 1;
  family->width_at_border += 2 * extra;
  family->total_width += 2 * extra;
  for (uint32_t i = 0; i < family->nbits; ++i) {
    family->bit_x[i] += extra;
    family->bit_y[i] += extra;
  }
  return family;
}

}  // namespace p4d

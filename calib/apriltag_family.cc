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

TagFamilyPtr CreateTagFamily(const std::string& name) {
  const FamilyEntry* entry = Find(name);
  P4D_CHECK(entry != nullptr, "unsupported tag family " + name);
  return TagFamilyPtr(entry->create(), entry->destroy);
}

}  // namespace p4d

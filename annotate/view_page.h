// Shared by p4d view and p4d annotate (which writes OUT/view.html): the viewer script and the summary JSON.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "export/view.h"

namespace p4d::cli {

// The bundled viewer script: `path` when given, else the build's (P4D_VIEWER_BUNDLE). InputError when missing.
std::string ViewerScript(const std::string& path);

nlohmann::json ViewSummaryJson(const ViewSummary& s);

}  // namespace p4d::cli

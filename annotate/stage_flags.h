// CLI flags and JSON of stage options shared by the single-stage commands and `p4d annotate`, so that a flag means
// the same in both and maps 1:1 to the options field.
#pragma once

#include <nlohmann/json.hpp>

#include "geometry/segment.h"
#include "tracks/tracker.h"

namespace CLI {
class App;
}

namespace p4d::cli {

void AddTrackerFlags(CLI::App* sub, TrackerOptions* options);
nlohmann::json TrackerOptionsJson(const TrackerOptions& options);
nlohmann::json TrackerSummaryJson(const TrackerSummary& summary);

void AddSegmentFlags(CLI::App* sub, SegmentOptions* options);
nlohmann::json SegmentOptionsJson(const SegmentOptions& options);

}  // namespace p4d::cli

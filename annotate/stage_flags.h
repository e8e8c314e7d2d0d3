// CLI flags and JSON of stage options shared by the single-stage commands and `p4d annotate`, so that a flag means
// the same in both and maps 1:1 to the options field.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "geometry/episode.h"
#include "geometry/segment/segment.h"
#include "tracks/tracker/tracker.h"
#include "tracks/tracks.h"

namespace CLI {
class App;
}

namespace p4d::cli {

// The queries of --queries (a tracks file; its frame count must match the episode) or --query-pixels (a CSV of
// camera,frame,u,v), or none; both given is an input error.
std::optional<Tracks> LoadQueries(const Episode& episode, const std::string& queries_path,
                                  const std::string& query_pixels_path);
// --queries TRACKS.h5 and --query-pixels Q.csv (read by LoadQueries), shared by track, annotate and gt static.
void AddQueryFlags(CLI::App* sub, std::string* queries, std::string* query_pixels);
// --robot-model (an MJCF file), shared by track, segment and annotate.
void AddRobotModelFlag(CLI::App* sub, std::string* robot_model);
// The robot's bodies posed by --robot-model and the episode's proprio.csv (tracks/sim/robot_kinematics.h), or null
// without a model.
std::unique_ptr<PosedBodies> MakePosedBodies(const std::string& robot_model, const Episode& episode);
nlohmann::json TrackerSummaryJson(const TrackerSummary& summary);

// The most MB of decoded frames kept for a command's later reads (geometry/frame_cache.h: an unlinked temporary file
// in $TMPDIR; frames decoded ahead of the passes on a thread of their own), [0, kMaxFrameCacheMb]; 0 = none, every
// pass decodes its frames again. Outputs are the same either way.
constexpr int64_t kDefaultFrameCacheMb = 2048;
constexpr int64_t kMaxFrameCacheMb = 1000000;
// --frame-cache-mb, shared by segment and annotate.
void AddFrameCacheFlag(CLI::App* sub, int64_t* frame_cache_mb);
// Checks --frame-cache-mb (an input error names `command`) and gives the episode its frame cache, none for 0.
void UseFrameCache(const std::string& command, int64_t frame_cache_mb, Episode* episode);

nlohmann::json SegmentSummaryJson(const SegmentSummary& summary);
// The robot's surface from --robot-model (tracks/sim/robot_kinematics.h), or null without a model.
std::unique_ptr<KnownBodies> MakeKnownBodies(const std::string& robot_model, const Episode& episode,
                                             const SegmentOptions& options);

}  // namespace p4d::cli

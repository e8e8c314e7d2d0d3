// Progress reporting for long loops. Library code never prints; it reports through this interface and the CLI
// draws progress bars. Every stage that loops over frames takes a `Progress*`, which may be null.
#pragma once

#include <cstdint>
#include <string>

namespace p4d {

class Progress {
 public:
  virtual ~Progress() = default;
  // A new phase named `what` with `total` steps (0 when the total is unknown).
  virtual void Start(const std::string& what, int64_t total) = 0;
  // `steps` more steps of the current phase are done.
  virtual void Advance(int64_t steps) = 0;
  // The current phase is done.
  virtual void Finish() = 0;
};

// Null-safe helpers, so stages can call them with a null Progress*.
inline void ProgressStart(Progress* progress, const std::string& what, int64_t total) {
  if (progress != nullptr) progress->Start(what, total);
}
inline void ProgressAdvance(Progress* progress, int64_t steps = 1) {
  if (progress != nullptr) progress->Advance(steps);
}
inline void ProgressFinish(Progress* progress) {
  if (progress != nullptr) progress->Finish();
}

}  // namespace p4d

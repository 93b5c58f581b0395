// Abandoning a long computation from another thread (`tressel render --watch`,
// when a newer edit arrives). The caller owns a CancelFlag and sets it; the
// modeling and the renderers check it between units of work (modeling stages,
// tiles, light-cache chunks, raster passes) and throw Cancelled, so a
// cancelled computation returns nothing and one that finishes is the same as
// without a flag. A null flag is never set: one pointer test per unit.
#pragma once

#include <atomic>
#include <stdexcept>

namespace tressel {

/// Set (from any thread) to abandon the computation that checks it.
using CancelFlag = std::atomic<bool>;

/// Thrown where a computation sees its CancelFlag set.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

/// Whether `flag` is given and set. Relaxed: the flag guards no data.
inline bool is_cancelled(const CancelFlag* flag) {
  return flag && flag->load(std::memory_order_relaxed);
}

/// Throws Cancelled if `flag` is given and set.
inline void check_cancel(const CancelFlag* flag) {
  if (is_cancelled(flag)) throw Cancelled();
}

}  // namespace tressel

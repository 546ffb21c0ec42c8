// The one clock wall times are measured with.
#ifndef HRC_BASE_CLOCK_H_
#define HRC_BASE_CLOCK_H_

#include <chrono>

namespace hrc {

// Returns seconds on the monotonic clock (steady_clock): for durations only, never a date.
inline double MonotonicSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace hrc

#endif  // HRC_BASE_CLOCK_H_

#pragma once

#include <chrono>

namespace occ {

/// Wall time since construction (or the last Restart), on the monotonic clock.
class Stopwatch {
  public:
    Stopwatch() : start_(Clock::now()) {}
    /// Seconds since the start.
    double Seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
    void Restart() { start_ = Clock::now(); }

  private:
    using Clock = std::chrono::steady_clock;
    Clock::time_point start_;
};

}  // namespace occ

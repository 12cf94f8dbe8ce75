#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace occ::cli {

/// A one-line progress bar on stderr, drawn only when stderr is a terminal (off in logs and CI).
/// Not thread-safe: call Update from one thread.
class Progress {
  public:
    Progress(std::string label, std::int64_t total);
    ~Progress();
    void Update(std::int64_t done, const std::string& note = {});
    void Finish();

  private:
    std::string label_;
    std::int64_t total_;
    bool enabled_;
    bool finished_ = false;
    std::chrono::steady_clock::time_point start_;
    std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace occ::cli

#pragma once

#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace occ::test {

namespace fs = std::filesystem;

/// CI sets OCCNL_NO_SKIP=1: there a test that cannot run is a failure, never a pass.
inline bool SkipsAreFailures() {
    const char* v = std::getenv("OCCNL_NO_SKIP");
    return v != nullptr && std::string(v) == "1";
}

}  // namespace occ::test

/// Runs the rest of the test only if `cond` holds: otherwise it is skipped with `why`, or fails
/// where skips are failures (OCCNL_NO_SKIP=1). The only way a test of this project skips.
#define OCCNL_NEEDS(cond, why)                                                          \
    if (cond) {                                                                         \
    } else if (::occ::test::SkipsAreFailures())                                         \
        FAIL() << "cannot run here, and OCCNL_NO_SKIP=1 makes that a failure: " << why; \
    else                                                                                \
        GTEST_SKIP() << why

namespace occ::test {

/// A fresh directory under the system temp dir, removed with its content on destruction.
class TempDir {
  public:
    TempDir() {
        static std::atomic<int> counter{0};
        path_ = fs::temp_directory_path() /
                ("occnl-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
        fs::remove_all(path_);
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const fs::path& path() const { return path_; }
    fs::path operator/(const std::string& name) const { return path_ / name; }

  private:
    fs::path path_;
};

inline void WriteRaw(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
}

inline void WriteText(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

inline std::vector<std::uint8_t> ReadRaw(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs `f` and returns the message of the occ::Error it throws ("" if it does not throw).
template <typename F>
std::string ErrorOf(F&& f) {
    try {
        f();
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

}  // namespace occ::test

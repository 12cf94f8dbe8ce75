// The programs' error line and exit status (#33, WEAK kinds): a usage error exits 2, anything
// else 1, and what a library wrapped around our message is not shown.
#include <gtest/gtest.h>

#include "occ/core/Error.hpp"

namespace occ {
namespace {

TEST(ErrorLine, UnwrapsTheDataLoadersTextAndKeepsOneLine) {
    const std::runtime_error wrapped(
        "Caught exception in DataLoader worker thread. Original message: refined/00/000005.occ: "
        "content hash differs from the manifest\nException raised from ... (most recent call "
        "first):\nframe #0: c10::Error::Error");
    EXPECT_EQ(ErrorLine(wrapped), "refined/00/000005.occ: content hash differs from the manifest");
    EXPECT_EQ(ErrorLine(Error("x.bin: 7 bytes, expected 8 (scan)")),
              "x.bin: 7 bytes, expected 8 (scan)");
    // Only the DataLoader's own prefix is removed.
    EXPECT_EQ(ErrorLine(Error("a: Original message: b")), "a: Original message: b");
}

TEST(ErrorLine, UsageErrorsExitTwoAndOthersOne) {
    EXPECT_EQ(ExitStatusOf(UsageError("--pack is needed")), 2);
    EXPECT_EQ(ExitStatusOf(Error("f: missing")), 1);
    EXPECT_EQ(ExitStatusOf(std::runtime_error("other")), 1);
    bool caught = false;
    try {
        FailUsage("--rows matches no row of ", 3, " tables");
    } catch (const Error& e) {  // a usage error is an occ::Error too
        caught = true;
        EXPECT_STREQ(e.what(), "--rows matches no row of 3 tables");
        EXPECT_EQ(ExitStatusOf(e), 2);
    }
    EXPECT_TRUE(caught);
}

}  // namespace
}  // namespace occ

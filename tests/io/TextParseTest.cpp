#include <gtest/gtest.h>

#include "TestUtil.hpp"
#include "occ/io/TextParse.hpp"

namespace occ::io {
namespace {

TEST(TextParse, LinesWithTrailingBlankAndCrlf) {
    const auto lines = SplitLines("1 2\r\n3 4\n\n\n", "f.txt");
    ASSERT_EQ(lines.size(), 2u);
    EXPECT_EQ(lines[0].text, "1 2");
    EXPECT_EQ(lines[1].number, 2);
    EXPECT_EQ(lines[1].text, "3 4");
    EXPECT_TRUE(SplitLines("", "f.txt").empty());
}

TEST(TextParse, BlankLineInTheMiddleIsAnError) {
    const std::string msg = test::ErrorOf([] { SplitLines("1\n\n2\n", "poses.txt"); });
    EXPECT_EQ(msg, "poses.txt line 2: empty line");
}

TEST(TextParse, NumbersAreCorrectlyRounded) {
    const auto f = ParseFloats("1.000000e+00 -9.043680e-12 +2.5 0.1", "f", 1);
    ASSERT_EQ(f.size(), 4u);
    EXPECT_EQ(f[0], 1.0f);
    EXPECT_EQ(f[1], -9.043680e-12f);
    EXPECT_EQ(f[2], 2.5f);
    EXPECT_EQ(f[3], 0.1f);
    EXPECT_EQ(ParseDoubles("0.1", "f", 1)[0], 0.1);
}

TEST(TextParse, BadTokensNameTheLine) {
    EXPECT_EQ(test::ErrorOf([] { ParseFloats("1 x2 3", "poses.txt", 7); }),
              "poses.txt line 7: 'x2' is not a number");
    EXPECT_EQ(test::ErrorOf([] { ParseFloats("1 nan", "poses.txt", 3); }),
              "poses.txt line 3: 'nan' is not finite");
    EXPECT_EQ(test::ErrorOf([] { ParseFloats("1e99", "t", 1); }),
              "t line 1: number '1e99' is out of range");
    EXPECT_EQ(test::ErrorOf([] { ParseFloats("1.5.2", "t", 1); }),
              "t line 1: '1.5.2' is not a number");
}

}  // namespace
}  // namespace occ::io

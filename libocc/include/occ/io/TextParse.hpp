#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace occ::io {

/// One non-empty line of a text file with its 1-based line number.
struct TextLine {
    int number = 0;
    std::string_view text;
};

/// Splits text into lines (LF or CRLF); blank lines are dropped only at the end of the file, a
/// blank line in the middle throws occ::Error("WHAT line N: empty line").
std::vector<TextLine> SplitLines(std::string_view text, const std::string& what);

/// Parses whitespace-separated numbers (locale-independent, correctly rounded). Throws
/// occ::Error("WHAT line N: ...") on a token that is not a finite number.
std::vector<float> ParseFloats(std::string_view text, const std::string& what, int line);
std::vector<double> ParseDoubles(std::string_view text, const std::string& what, int line);

}  // namespace occ::io

#include "occ/io/TextParse.hpp"

#include <charconv>
#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::io {

std::vector<TextLine> SplitLines(std::string_view text, const std::string& what) {
    std::vector<TextLine> lines;
    int number = 0;
    int first_blank = 0;  // line number of a blank line not yet followed by content
    std::size_t pos = 0;
    while (pos < text.size()) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string_view::npos) end = text.size();
        std::string_view line = text.substr(pos, end - pos);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        ++number;
        const bool blank = line.find_first_not_of(" \t") == std::string_view::npos;
        if (blank) {
            if (first_blank == 0) first_blank = number;
        } else {
            if (first_blank != 0) Fail(what, " line ", first_blank, ": empty line");
            lines.push_back({number, line});
        }
        pos = end + 1;
    }
    return lines;
}

namespace {

template <typename T>
std::vector<T> ParseNumbers(std::string_view text, const std::string& what, int line) {
    std::vector<T> values;
    const char* p = text.data();
    const char* end = text.data() + text.size();
    while (true) {
        while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
        if (p == end) break;
        const char* token_end = p;
        while (token_end < end && *token_end != ' ' && *token_end != '\t' && *token_end != '\r') {
            ++token_end;
        }
        // from_chars does not take a leading '+'; C's strtod does, so accept it too.
        const char* start = (*p == '+' && token_end - p > 1) ? p + 1 : p;
        T value{};
        const auto [ptr, ec] = std::from_chars(start, token_end, value);
        const std::string token(p, token_end);
        if (ec == std::errc::result_out_of_range) {
            Fail(what, " line ", line, ": number '", token, "' is out of range");
        }
        if (ec != std::errc() || ptr != token_end) {
            Fail(what, " line ", line, ": '", token, "' is not a number");
        }
        if (!std::isfinite(value)) Fail(what, " line ", line, ": '", token, "' is not finite");
        values.push_back(value);
        p = token_end;
    }
    return values;
}

}  // namespace

std::vector<float> ParseFloats(std::string_view text, const std::string& what, int line) {
    return ParseNumbers<float>(text, what, line);
}

std::vector<double> ParseDoubles(std::string_view text, const std::string& what, int line) {
    return ParseNumbers<double>(text, what, line);
}

}  // namespace occ::io

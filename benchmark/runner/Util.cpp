#include "Util.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>

#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"

namespace occ::bench {

std::string UtcNow() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    ::gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

std::string HashText(const std::string& text) {
    Sha256 h;
    h.Update(text.data(), text.size());
    return h.HexDigest();
}

std::string Fixed2(double v) {
    if (!std::isfinite(v)) return "n/a";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return buf;
}

std::string ScriptSafeJson(const std::string& json_text) {
    std::string out;
    out.reserve(json_text.size());
    for (const char c : json_text) {
        if (c == '<')
            out += "\\u003c";
        else
            out += c;
    }
    return out;
}

std::string MdCell(const std::string& text) {
    std::string out;
    for (const char c : text) {
        switch (c) {
            case '|':
                out += "\\|";
                break;
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '\n':
            case '\r':
                out += ' ';
                break;
            default:
                out += c;
        }
    }
    return out;
}

void CheckOwnTree(const std::filesystem::path& root, const std::string& why) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status top = fs::symlink_status(root, ec);
    if (fs::is_symlink(top)) Fail(root.string(), ": a link (", why, ")");
    if (!fs::is_directory(top)) Fail(root.string(), ": not a directory");
    // recursive_directory_iterator does not enter linked directories; each entry is judged by its
    // own status, not its target's.
    for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::end(it);
         it.increment(ec)) {
        const fs::file_status st = it->symlink_status(ec);
        if (ec) break;
        if (fs::is_symlink(st)) Fail(it->path().string(), ": a link (", why, ")");
        if (!fs::is_directory(st) && !fs::is_regular_file(st))
            Fail(it->path().string(), ": not a regular file (a FIFO, socket or device)");
    }
    if (ec) Fail(root.string(), ": cannot list (", ec.message(), ")");
}

}  // namespace occ::bench

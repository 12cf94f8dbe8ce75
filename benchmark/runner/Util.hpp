#pragma once

// Small helpers the runner's modules share.
#include <filesystem>
#include <string>

namespace occ::bench {

/// The current time in UTC, ISO 8601 ("2026-12-15T08:43:45Z").
std::string UtcNow();
/// SHA-256 of `text`, 64 hex digits.
std::string HashText(const std::string& text);
/// A percentage or score with two decimals ("12.34"; "n/a" for NaN and infinities).
std::string Fixed2(double v);

/// JSON text that may sit inside an HTML <script> element: every "<" (which can only occur inside
/// a JSON string) written as \u003c, so that neither "</script" nor "<!--" appears.
std::string ScriptSafeJson(const std::string& json_text);
/// Text for one cell of a Markdown table: "|" escaped, "&", "<", ">" as HTML entities (Markdown
/// renderers pass raw HTML, and "<!--" would hide the rest of the page), line breaks as spaces.
std::string MdCell(const std::string& text);

/// Refuses a tree that is not made only of folders and regular files: a link anywhere (at any
/// depth, the root included) or a FIFO, socket or device. For what others made that the runner
/// reads: a predictions submission, a run's predictions ("PATH: a link (WHY)").
void CheckOwnTree(const std::filesystem::path& root, const std::string& why);

}  // namespace occ::bench

// The report and the leaderboard pages of a stored results directory (tests/data/
// runner-results.tar.zst: a real cpu-small run of Tables I-III over 3 seeds, one seed's result
// left out, and two leaderboard entries; made by tests/benchmark/make_results_fixture.py) are
// byte for byte those the runner wrote before its rendering code was split into functions
// (tests/data/runner-render.sha256, written by the code before the split). The only bytes that
// differ between runs, the report's "report by occnl-bench VERSION (COMMIT), TIME", are replaced
// by a fixed text before hashing.
//
// To change what the pages say on purpose: OCCNL_RENDER_GOLDENS=FILE writes the new hashes to
// FILE (and the test fails, so that the change is reviewed and the file replaced by hand).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "BenchFixture.hpp"
#include "Leaderboard.hpp"
#include "Report.hpp"
#include "occ/core/Sha256.hpp"

namespace occ::test {
namespace {

// Every file under dir (relative path -> SHA-256), with the run-dependent tool line fixed.
std::map<std::string, std::string> Hashes(const fs::path& dir) {
    std::map<std::string, std::string> out;
    const std::regex tool(
        "report by occnl-bench [^ ]+ \\([^)]*\\), [0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9:]{8}Z");
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        std::string text = io::ReadText(e.path());
        text = std::regex_replace(text, tool, "report by occnl-bench VERSION (COMMIT), TIME");
        out[fs::relative(e.path(), dir).string()] = Sha256::Hex(text.data(), text.size());
    }
    return out;
}

TEST(Render, ReportAndLeaderboardOfAStoredResultsDirectoryAreUnchanged) {
    TempDir d;
    const std::string untar = "tar --zstd -xf " + std::string(OCCNL_TESTS_DIR) +
                              "/data/runner-results.tar.zst -C " + d.path().string();
    ASSERT_EQ(std::system(untar.c_str()), 0) << untar;
    const fs::path results = d / "results";
    bench::WriteReport(results, d / "report", false);
    bench::RenderLeaderboard(results);

    std::map<std::string, std::string> got;
    for (const auto& [f, h] : Hashes(d / "report")) got["report/" + f] = h;
    for (const auto& [f, h] : Hashes(results / "leaderboard"))
        if (f.rfind("entries/", 0) != 0) got["leaderboard/" + f] = h;
    ASSERT_GE(got.size(), 7u);  // report.{md,html,tex,json}, plots, leaderboard.{md,html}

    if (const char* out = std::getenv("OCCNL_RENDER_GOLDENS")) {
        std::ofstream f(out);
        for (const auto& [file, h] : got) f << h << "  " << file << "\n";
        FAIL() << "wrote " << got.size() << " hashes to " << out << "; review and replace "
               << "tests/data/runner-render.sha256";
    }
    std::map<std::string, std::string> want;
    std::istringstream in(
        io::ReadText(std::string(OCCNL_TESTS_DIR) + "/data/runner-render.sha256"));
    for (std::string h, file; in >> h >> file;) want[file] = h;
    EXPECT_EQ(got, want);
    // What the pages hold, so that a failure above is not the only witness.
    const std::string md = io::ReadText(d / "report/report.md");
    EXPECT_NE(md.find("cpu-small"), std::string::npos);
    const std::string board = io::ReadText(results / "leaderboard/leaderboard.md");
    EXPECT_NE(board.find("fixture-method"), std::string::npos);
    EXPECT_NE(board.find("fixture-predictions"), std::string::npos);
}

}  // namespace
}  // namespace occ::test

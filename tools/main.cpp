// occnl: the OccNL data toolkit. Exit codes: 0 success, 1 bad input or failure, 2 usage error.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "Commands.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"

int main(int argc, char** argv) {
    // The commands allocate and free frame-sized buffers (megabytes) over and over. By default
    // glibc returns each block over 128 KB to the kernel when it is freed, and every page of the
    // next one comes back through a page fault (several microseconds each on virtual machines).
    // Keep freed memory in the process for reuse instead: the peak is unchanged.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    CLI::App app{"occnl: SemanticKITTI semantic occupancy under label noise (OccNL toolkit)",
                 "occnl"};
    app.set_version_flag("--version", occ::ToolString("occnl"));
    app.require_subcommand(1);
    app.footer("Run `occnl <command> --help` for the options and an example of each command.");
    occ::cli::RegisterInfo(app);
    occ::cli::RegisterSynth(app);
    occ::cli::RegisterVoxelize(app);
    occ::cli::RegisterRefine(app);
    occ::cli::RegisterNoise(app);
    occ::cli::RegisterPack(app);
    occ::cli::RegisterRender(app);
    occ::cli::RegisterEval(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return 2;
    } catch (const std::exception& e) {
        return occ::ReportError("occnl", e);
    }
    return 0;
}

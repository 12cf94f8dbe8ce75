#pragma once

#include <CLI/CLI.hpp>

namespace occ::cli {

/// Each subcommand adds itself to the app; its callback does the work and throws occ::Error on
/// bad input (main prints one line and exits 1).
void RegisterInfo(CLI::App& app);
void RegisterSynth(CLI::App& app);
void RegisterVoxelize(CLI::App& app);
void RegisterRefine(CLI::App& app);
void RegisterEval(CLI::App& app);
void RegisterNoise(CLI::App& app);
void RegisterPack(CLI::App& app);
void RegisterRender(CLI::App& app);

}  // namespace occ::cli

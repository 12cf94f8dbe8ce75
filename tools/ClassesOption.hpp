#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "occ/io/ClassTableIo.hpp"

namespace occ::cli {

/// The `--classes FILE` option every command that reads labels takes: the shipped class table, or
/// a user's semantic-kitti.yaml.
struct ClassesOption {
    std::string path;
    std::unique_ptr<ClassTable> own;

    void AddTo(CLI::App* cmd) {
        cmd->add_option("--classes", path,
                        "A semantic-kitti.yaml to use instead of the shipped one");
    }
    const ClassTable& Get() {
        if (path.empty()) return io::DefaultClassTable();
        if (!own) own = std::make_unique<ClassTable>(io::LoadClassTable(path));
        return *own;
    }
};

}  // namespace occ::cli

#pragma once

// The python3-torch restatements of the trainer's blocks (tests/trainer/*_oracle.py): running one
// and reading the tensors it saved (a plain dict, torch.save).
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "TestUtil.hpp"
#include "eval/PythonOracle.hpp"
#include "occ/io/Files.hpp"

namespace occ::test {

inline bool HaveTorchvision() {
    return std::system("/usr/bin/python3 -c 'import torchvision' > /dev/null 2>&1") == 0;
}

inline std::map<std::string, torch::Tensor> LoadDict(const std::filesystem::path& file) {
    const std::vector<std::uint8_t> bytes = io::ReadBytes(file);
    const c10::IValue v = torch::pickle_load(std::vector<char>(bytes.begin(), bytes.end()));
    std::map<std::string, torch::Tensor> out;
    for (const auto& e : v.toGenericDict()) out[e.key().toStringRef()] = e.value().toTensor();
    return out;
}

/// max |a - b| / max |b|.
inline double MaxRelative(const torch::Tensor& a, const torch::Tensor& b) {
    return ((a - b).abs().max() / (b.abs().max() + 1e-30)).item<double>();
}

/// Runs tests/trainer/SCRIPT WEIGHTS ORACLE in `d` (w.pt, oracle.pt); the oracle's tensors.
inline std::map<std::string, torch::Tensor> Oracle(const TempDir& d, const std::string& script) {
    EXPECT_EQ(RunPython(std::string(OCCNL_TESTS_DIR) + "/trainer/" + script + " " +
                        (d / "w.pt").string() + " " + (d / "oracle.pt").string()),
              0)
        << script;
    return LoadDict(d / "oracle.pt");
}

}  // namespace occ::test

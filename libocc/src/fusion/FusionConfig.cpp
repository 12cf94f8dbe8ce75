#include "occ/fusion/FusionConfig.hpp"

#include <cmath>

#include "occ/core/DataPath.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/StrictYaml.hpp"

namespace occ::fusion {

void FusionConfig::Validate() const {
    grid.Validate();
    if (!(min_range >= 0.0f) || !(max_range > min_range) || !std::isfinite(max_range)) {
        Fail("fusion: need 0 <= min_range < max_range, got ", min_range, " and ", max_range);
    }
    if (past < 0 || future < 0) Fail("fusion: past and future scan counts must be >= 0");
    if (past > 10000 || future > 10000) Fail("fusion: past / future scan counts above 10000");
    if (dilate < 0 || dilate > 10) Fail("fusion: dilate must be in 0..10, got ", dilate);
    if (stride <= 0) Fail("fusion: stride must be positive, got ", stride);
}

std::string FusionConfig::Describe() const {
    return Str("past=", past, " future=", future, " dilate=", dilate, " masks=", ToString(masks),
               " range=[", min_range, ",", max_range, "] ego_filter=", ego_filter ? "on" : "off",
               " stride=", stride, " grid=", grid.Describe());
}

const char* ToString(MaskMode mode) {
    return mode == MaskMode::kOfficial ? "official" : "geometric";
}

MaskMode ParseMaskMode(const std::string& text) {
    if (text == "official") return MaskMode::kOfficial;
    if (text == "geometric") return MaskMode::kGeometric;
    Fail("unknown mask mode '", text, "' (official | geometric)");
}

FusionConfig TrailingPreset(const std::string& name, FusionConfig base) {
    const std::string file = DataFile("trailing-presets.yaml").string();
    const YAML::Node root = yaml::LoadFile(file);
    const YAML::Node preset = root[name];
    if (!preset)
        Fail("unknown trailing preset '", name, "' (mild | moderate | severe, see ", file, ")");
    yaml::Fields fields = yaml::Fields::Reader(preset, {file, name});
    fields("past", base.past)("future", base.future)("dilate", base.dilate).Close();
    base.Validate();
    return base;
}

}  // namespace occ::fusion

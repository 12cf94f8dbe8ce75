#pragma once

// The trainer tests' pack: the pack tests' synthetic tree (tests/pack/PackFixture.hpp) built with
// its refined and asym-50 variants, once per test program.
#include "occ/io/ClassTableIo.hpp"
#include "occ/pack/Builder.hpp"
#include "pack/PackFixture.hpp"

namespace occ::test {

inline const fs::path& Asym50TestPack() {
    static TempDir dir;
    static const fs::path path = [] {
        pack::BuildOptions o;
        o.variants = {"asym-50"};
        pack::BuildPack(PackData::Get().Root(), dir / "pack", PackData::Get().MakeRecipe(),
                        io::DefaultClassTable(), o);
        return dir / "pack";
    }();
    return path;
}

}  // namespace occ::test

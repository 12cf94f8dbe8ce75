#include "occ/labels/TrainIds.hpp"

#include "occ/core/Error.hpp"

namespace occ::labels {

std::vector<std::uint8_t> TrainIds(const std::vector<std::uint16_t>& raw,
                                   const std::vector<std::uint8_t>& invalid,
                                   const ClassTable& classes) {
    if (raw.size() != invalid.size())
        Fail("TrainIds: ", raw.size(), " labels but ", invalid.size(), " invalid bits");
    std::vector<std::uint8_t> train(raw.size());
    for (std::size_t v = 0; v < raw.size(); ++v)
        train[v] = invalid[v] != 0 ? ClassTable::kIgnore : classes.EvalId(raw[v]);
    return train;
}

}  // namespace occ::labels

#include "occ/core/ClassTable.hpp"

#include "occ/core/Error.hpp"

namespace occ {

ClassTable::ClassTable(ClassTableData data, std::string source)
    : data_(std::move(data)), source_(std::move(source)) {
    if (data_.train_to_raw.size() != static_cast<std::size_t>(kNumTrain)) {
        Fail(source_, ": learning_map_inv has ", data_.train_to_raw.size(), " train ids, expected ",
             kNumTrain);
    }
    if (data_.train_ignored.size() != static_cast<std::size_t>(kNumTrain)) {
        Fail(source_, ": learning_ignore has ", data_.train_ignored.size(), " train ids, expected ",
             kNumTrain);
    }
    eval_lut_.fill(kIgnore);  // unknown raw ids are ignored by the evaluation
    index_.fill(-1);
    for (std::size_t n = 0; n < data_.raw_classes.size(); ++n) {
        const RawClass& c = data_.raw_classes[n];
        if (known_[c.raw] != 0) Fail(source_, ": raw id ", c.raw, " is listed twice");
        if (c.train >= kNumTrain) {
            Fail(source_, ": raw id ", c.raw, " maps to train id ", int{c.train}, ", outside 0..",
                 kNumTrain - 1);
        }
        known_[c.raw] = 1;
        moving_[c.raw] = c.moving ? 1 : 0;
        train_lut_[c.raw] = c.train;
        // evaluate_completion.py: 0 stays empty; other ids mapped to 0 (outlier, other-structure,
        // other-object) are ignored.
        eval_lut_[c.raw] = c.raw == 0 ? 0 : (c.train == 0 ? kIgnore : c.train);
        index_[c.raw] = static_cast<int>(n);
    }
    if (known_[0] == 0 || train_lut_[0] != 0) Fail(source_, ": raw id 0 must exist and map to 0");
    for (int t = 0; t < kNumTrain; ++t) {
        const std::uint16_t raw = data_.train_to_raw[static_cast<std::size_t>(t)];
        if (known_[raw] == 0)
            Fail(source_, ": learning_map_inv sends ", t, " to unknown raw id ", raw);
        if (train_lut_[raw] != t) {
            Fail(source_, ": learning_map_inv sends ", t, " to raw id ", raw, ", which maps to ",
                 int{train_lut_[raw]});
        }
    }
    if (data_.train_names.empty()) {
        for (int t = 0; t < kNumTrain; ++t) {
            data_.train_names.push_back(t == 0 ? "empty" : Raw(RawOfTrain(t)).name);
        }
    } else if (data_.train_names.size() != static_cast<std::size_t>(kNumTrain)) {
        Fail(source_, ": train_names has ", data_.train_names.size(), " entries, expected ",
             kNumTrain);
    }
}

std::uint16_t ClassTable::RawOfTrain(int train) const {
    if (train < 0 || train >= kNumTrain) Fail("train id ", train, " is outside 0..", kNumTrain - 1);
    return data_.train_to_raw[static_cast<std::size_t>(train)];
}

const std::string& ClassTable::TrainName(int train) const {
    RawOfTrain(train);  // range check
    return data_.train_names[static_cast<std::size_t>(train)];
}

Rgb ClassTable::TrainRgb(int train) const { return Raw(RawOfTrain(train)).rgb; }

const RawClass& ClassTable::Raw(std::uint16_t raw) const {
    if (index_[raw] < 0) Fail(source_, ": raw id ", raw, " is not in the class table");
    return data_.raw_classes[static_cast<std::size_t>(index_[raw])];
}

}  // namespace occ

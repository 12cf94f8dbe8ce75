#include "occ/eval/Confusion.hpp"

#include <cstring>
#include <numeric>

namespace occ::eval {

void ConfusionMatrix::Merge(const ConfusionMatrix& other) {
    for (std::size_t c = 0; c < counts_.size(); ++c) counts_[c] += other.counts_[c];
}

std::uint64_t ConfusionMatrix::Total() const {
    return std::accumulate(counts_.begin(), counts_.end(), std::uint64_t{0});
}

namespace {

// Blocks of 16 voxels in which the prediction and the target are all 0 (empty predicted as empty,
// every voxel evaluated) are the bulk of a frame; they are counted 16 at a time from an OR of
// machine words. Everything else goes through the per-voxel path.
constexpr std::size_t kBlock = 16;

template <typename T, std::size_t kCount = kBlock>
std::uint64_t OrWords(const T* p) {
    std::uint64_t words[kCount * sizeof(T) / 8];
    std::memcpy(words, p, sizeof words);
    std::uint64_t acc = 0;
    for (const std::uint64_t w : words) acc |= w;
    return acc;
}

std::uint64_t AndWords(const std::uint8_t* p) {
    std::uint64_t words[kBlock / 8];
    std::memcpy(words, p, sizeof words);
    std::uint64_t acc = ~std::uint64_t{0};
    for (const std::uint64_t w : words) acc &= w;
    return acc;
}

// lut: prediction value -> train id, 255 for values that are not a class.
template <typename T, typename Lut>
std::int64_t Accumulate(const T* pred, const std::uint8_t* target, std::size_t n, const Lut& lut,
                        ConfusionMatrix& conf) {
    std::uint64_t* counts = conf.Data();
    std::uint64_t zero_zero = 0;
    std::int64_t bad = 0;
    const auto one = [&](std::size_t v) {
        const std::uint8_t p = lut[pred[v]];
        const std::uint8_t g = target[v];
        if (p < kNumClasses) {
            if (g != kNotEvaluated) ++counts[static_cast<std::size_t>(p) * kNumClasses + g];
        } else if (p == EvalLut::kUnknown || g != kNotEvaluated) {
            ++bad;
        }
    };
    std::size_t v = 0;
    for (; v + kBlock <= n; v += kBlock) {
        if (OrWords(pred + v) == 0) {  // lut[0] is 0 for both LUTs: raw 0 is "empty"
            const std::uint64_t t = OrWords(target + v);
            if (t == 0) {
                zero_zero += kBlock;
                continue;
            }
            if (AndWords(target + v) == ~std::uint64_t{0}) continue;  // nothing evaluated
        }
        for (std::size_t u = v; u < v + kBlock; ++u) one(u);
    }
    for (; v < n; ++v) one(v);
    counts[0] += zero_zero;
    return bad;
}

struct TrainLut {
    std::uint8_t operator[](std::uint8_t v) const {
        return v < kNumClasses ? v : EvalLut::kUnknown;
    }
};

}  // namespace

EvalLut::EvalLut(const ClassTable& classes) {
    for (std::size_t r = 0; r < lut_.size(); ++r) {
        const auto raw = static_cast<std::uint16_t>(r);
        lut_[r] = classes.IsKnown(raw) ? classes.EvalId(raw) : kUnknown;
    }
}

namespace {

// Byte b of kExpand[bits] is 0xFF where bit 7 - b of `bits` is set (packbits order): the target of
// 8 empty voxels, invalid ones not evaluated.
constexpr std::array<std::uint64_t, 256> MakeExpand() {
    std::array<std::uint64_t, 256> t{};
    for (std::size_t bits = 0; bits < 256; ++bits) {
        for (unsigned b = 0; b < 8; ++b) {
            if (((bits >> (7 - b)) & 1u) != 0) t[bits] |= std::uint64_t{0xFF} << (8 * b);
        }
    }
    return t;
}
constexpr std::array<std::uint64_t, 256> kExpand = MakeExpand();

}  // namespace

TargetCheck MakeTarget(const std::uint16_t* raw, const std::uint8_t* invalid_packed, std::size_t n,
                       const EvalLut& lut, std::uint8_t* target) {
    TargetCheck check;
    std::size_t v = 0;
    for (; v + 8 <= n; v += 8) {
        const std::uint8_t bits = invalid_packed[v / 8];
        if (OrWords<std::uint16_t, 8>(raw + v) == 0) {  // 8 empty voxels: raw 0 -> 0
            std::memcpy(target + v, &kExpand[bits], 8);
            continue;
        }
        for (std::size_t u = v; u < v + 8; ++u) {
            const std::uint8_t t = lut[raw[u]];
            if (t == EvalLut::kUnknown && check.unknown_voxel < 0) {
                check.unknown_voxel = static_cast<std::int64_t>(u);
                check.unknown_value = raw[u];
            }
            const bool invalid = ((bits >> (7 - (u - v))) & 1u) != 0;
            target[u] = invalid || t == EvalLut::kUnknown ? kNotEvaluated : t;
        }
    }
    for (; v < n; ++v) {
        const std::uint8_t t = lut[raw[v]];
        if (t == EvalLut::kUnknown && check.unknown_voxel < 0) {
            check.unknown_voxel = static_cast<std::int64_t>(v);
            check.unknown_value = raw[v];
        }
        const bool invalid = ((invalid_packed[v / 8] >> (7 - v % 8)) & 1u) != 0;
        target[v] = invalid || t == EvalLut::kUnknown ? kNotEvaluated : t;
    }
    return check;
}

std::int64_t AccumulateRaw(const std::uint16_t* pred_raw, const std::uint8_t* target, std::size_t n,
                           const EvalLut& lut, ConfusionMatrix& conf) {
    return Accumulate(pred_raw, target, n, lut, conf);
}

std::int64_t AccumulateTrain(const std::uint8_t* pred_train, const std::uint8_t* target,
                             std::size_t n, ConfusionMatrix& conf) {
    return Accumulate(pred_train, target, n, TrainLut{}, conf);
}

}  // namespace occ::eval

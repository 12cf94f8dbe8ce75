#include "occ/pack/FrameFile.hpp"

#include <zstd.h>

#include <cstring>

#include "occ/core/ClassTable.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"

namespace occ::pack {

namespace {

constexpr char kMagic[8] = {'O', 'C', 'C', 'N', 'L', 'P', 'K', '1'};
constexpr std::size_t kHeader = 32;

void Put32(std::uint8_t* p, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void Put64(std::uint8_t* p, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t Get32(const std::uint8_t* p) {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}
std::uint64_t Get64(const std::uint8_t* p) {
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}

// labels, then the invalid mask packed (numpy packbits order), into `out` (reused).
void ContentInto(const PackFrame& frame, std::vector<std::uint8_t>& out) {
    const std::size_t n = frame.labels.size();
    out.resize(n + (n + 7) / 8);
    std::memcpy(out.data(), frame.labels.data(), n);
    std::uint8_t* bits = out.data() + n;
    const std::uint8_t* inv = frame.invalid.data();
    const std::size_t full = n / 8;
    for (std::size_t b = 0; b < full; ++b) {
        const std::uint8_t* v = inv + 8 * b;
        bits[b] = static_cast<std::uint8_t>((v[0] << 7) | (v[1] << 6) | (v[2] << 5) | (v[3] << 4) |
                                            (v[4] << 3) | (v[5] << 2) | (v[6] << 1) | v[7]);
    }
    if (full * 8 < n) {
        bits[full] = 0;
        for (std::size_t v = full * 8; v < n; ++v) {
            if (inv[v] != 0) bits[full] |= static_cast<std::uint8_t>(0x80u >> (v % 8));
        }
    }
}

// One compression and one decompression context per thread, reused from frame to frame.
struct ZstdContexts {
    ZSTD_CCtx* c = ZSTD_createCCtx();
    ZSTD_DCtx* d = ZSTD_createDCtx();
    std::vector<std::uint8_t> content;
    std::vector<std::uint8_t> compressed;
    ~ZstdContexts() {
        ZSTD_freeCCtx(c);
        ZSTD_freeDCtx(d);
    }
};
ZstdContexts& Contexts() {
    thread_local ZstdContexts contexts;
    return contexts;
}

void CheckFrame(const PackFrame& f, std::size_t n, const std::string& what) {
    if (f.labels.size() != n || f.invalid.size() != n)
        Fail(what, ": ", f.labels.size(), " labels and ", f.invalid.size(), " mask values for ", n,
             " voxels");
    for (std::size_t v = 0; v < n; ++v) {
        const std::uint8_t l = f.labels[v];
        if (l >= ClassTable::kNumTrain && l != ClassTable::kIgnore)
            Fail(what, ": voxel ", v, " has label ", unsigned{l}, " (not 0..19 or 255)");
        if (f.invalid[v] > 1)
            Fail(what, ": voxel ", v, " has invalid value ", unsigned{f.invalid[v]});
        if (f.invalid[v] == 1 && l != ClassTable::kIgnore)
            Fail(what, ": voxel ", v, " is invalid but labelled ", unsigned{l}, " (must be 255)");
    }
}

}  // namespace

std::vector<std::uint8_t> EncodeFrame(const PackFrame& frame, const GridSpec& grid,
                                      int zstd_level) {
    const auto n = static_cast<std::size_t>(grid.NumVoxels());
    CheckFrame(frame, n, "pack frame");
    ZstdContexts& z = Contexts();
    std::vector<std::uint8_t>& content = z.content;
    ContentInto(frame, content);
    std::vector<std::uint8_t>& out = z.compressed;
    out.resize(kHeader + ZSTD_compressBound(content.size()));
    std::memcpy(out.data(), kMagic, 8);
    Put32(out.data() + 8, kFormatVersion);
    for (int a = 0; a < 3; ++a)
        Put32(out.data() + 12 + 4 * a,
              static_cast<std::uint32_t>(grid.dims[static_cast<std::size_t>(a)]));
    Put64(out.data() + 24, content.size());
    ZSTD_CCtx* cctx = z.c;
    ZSTD_CCtx_reset(cctx, ZSTD_reset_session_and_parameters);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, zstd_level);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 1);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 1);
    const std::size_t size = ZSTD_compress2(cctx, out.data() + kHeader, out.size() - kHeader,
                                            content.data(), content.size());
    if (ZSTD_isError(size))
        Fail("pack frame: zstd compression failed (", ZSTD_getErrorName(size), ")");
    return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(kHeader + size)};
}

PackFrame DecodeFrame(const std::vector<std::uint8_t>& bytes, const GridSpec& grid,
                      const std::string& what) {
    if (bytes.size() < kHeader)
        Fail(what, ": ", bytes.size(), " bytes, shorter than the 32-byte header (truncated)");
    if (std::memcmp(bytes.data(), kMagic, 8) != 0)
        Fail(what, ": not an OccNL pack frame (bad magic)");
    const std::uint32_t version = Get32(bytes.data() + 8);
    if (version != static_cast<std::uint32_t>(kFormatVersion))
        Fail(what, ": pack format version ", version, ", this tool reads version ", kFormatVersion);
    for (int a = 0; a < 3; ++a) {
        const std::uint32_t d = Get32(bytes.data() + 12 + 4 * a);
        if (d != static_cast<std::uint32_t>(grid.dims[static_cast<std::size_t>(a)]))
            Fail(what, ": grid dims in the file differ from the pack's ", grid.Describe());
    }
    const auto n = static_cast<std::size_t>(grid.NumVoxels());
    const std::uint64_t content_size = Get64(bytes.data() + 24);
    if (content_size != n + grid.PackedBytes())
        Fail(what, ": content of ", content_size, " bytes, expected ", n + grid.PackedBytes());
    ZstdContexts& z = Contexts();
    std::vector<std::uint8_t>& content = z.content;
    content.resize(content_size);
    const std::size_t got = ZSTD_decompressDCtx(z.d, content.data(), content.size(),
                                                bytes.data() + kHeader, bytes.size() - kHeader);
    if (ZSTD_isError(got))
        Fail(what, ": corrupted or truncated payload (zstd: ", ZSTD_getErrorName(got), ")");
    if (got != content_size) Fail(what, ": payload holds ", got, " bytes, expected ", content_size);
    PackFrame f;
    f.labels.assign(content.begin(), content.begin() + static_cast<std::ptrdiff_t>(n));
    f.invalid.resize(n);
    const std::uint8_t* bits = content.data() + n;
    for (std::size_t v = 0; v < n; ++v)
        f.invalid[v] = static_cast<std::uint8_t>((bits[v / 8] >> (7 - v % 8)) & 1u);
    CheckFrame(f, n, what);
    return f;
}

std::string ContentHash(const PackFrame& frame) {
    std::vector<std::uint8_t> content;
    ContentInto(frame, content);
    return Sha256::Hex(content.data(), content.size());
}

ClassCounts CountClasses(const std::vector<std::uint8_t>& labels) {
    ClassCounts c{};
    constexpr std::uint8_t kTrain = ClassTable::kNumTrain;  // slot kTrain: ignored
    for (const std::uint8_t l : labels) ++c[l < kTrain ? l : kTrain];
    return c;
}

void CountTransitions(const std::vector<std::uint8_t>& clean,
                      const std::vector<std::uint8_t>& noisy, TransitionCounts& into) {
    if (clean.size() != noisy.size())
        Fail("transitions: frames of ", clean.size(), " and ", noisy.size(), " voxels");
    constexpr std::uint8_t kTrain = ClassTable::kNumTrain;  // slot kTrain: ignored
    // Counted in a flat table of 32-bit counters (a frame has fewer than 2^32 voxels), then added.
    std::vector<std::uint32_t> local(kCountSlots * kCountSlots, 0);
    for (std::size_t v = 0; v < clean.size(); ++v) {
        const std::uint8_t a = clean[v] < kTrain ? clean[v] : kTrain;
        const std::uint8_t b = noisy[v] < kTrain ? noisy[v] : kTrain;
        ++local[static_cast<std::size_t>(a) * kCountSlots + b];
    }
    for (std::size_t a = 0; a < kCountSlots; ++a)
        for (std::size_t b = 0; b < kCountSlots; ++b) into[a][b] += local[a * kCountSlots + b];
}

}  // namespace occ::pack

#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace occ {

/// SHA-256 (FIPS 180-4), incremental. The content hashes of packs and the source fingerprint use
/// it, so anyone can check them with `sha256sum` or Python's hashlib.
class Sha256 {
  public:
    Sha256();
    void Update(const void* data, std::size_t size);
    /// The digest; the object must not be updated afterwards.
    std::array<std::uint8_t, 32> Finish();
    /// Finish() as 64 lowercase hex digits.
    std::string HexDigest();

    static std::string Hex(const void* data, std::size_t size);

  private:
    void Block(const std::uint8_t* p);
    std::array<std::uint32_t, 8> h_;
    std::array<std::uint8_t, 64> buffer_{};
    std::size_t buffered_ = 0;
    std::uint64_t length_ = 0;
};

}  // namespace occ

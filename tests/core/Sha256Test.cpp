#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "occ/core/Sha256.hpp"

namespace occ {
namespace {

// FIPS 180-4 / NIST example vectors.
TEST(Sha256, StandardVectors) {
    EXPECT_EQ(Sha256::Hex("", 0),
              "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(Sha256::Hex("abc", 3),
              "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    const std::string two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    EXPECT_EQ(Sha256::Hex(two.data(), two.size()),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    const std::string million(1000000, 'a');
    EXPECT_EQ(Sha256::Hex(million.data(), million.size()),
              "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, IncrementalEqualsOneShot) {
    std::vector<std::uint8_t> data(1000);
    for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i * 7 + 3);
    const std::string whole = Sha256::Hex(data.data(), data.size());
    for (const std::size_t chunk : {1u, 7u, 63u, 64u, 65u, 500u}) {
        Sha256 h;
        for (std::size_t p = 0; p < data.size(); p += chunk)
            h.Update(data.data() + p, std::min(chunk, data.size() - p));
        EXPECT_EQ(h.HexDigest(), whole) << chunk;
    }
}

}  // namespace
}  // namespace occ

#include <gtest/gtest.h>

#include <cmath>

#include "occ/core/Random.hpp"
#include "occ/synth/Street.hpp"

namespace occ::synth {
namespace {

Street TestStreet(const std::string& layout = "city") {
    StreetConfig c;
    c.layout = layout;
    c.straight_before = 60;
    c.turn_radius = 35;
    c.turn_angle_deg = 80;
    return Street(c, -100, 300);
}

TEST(Street, CentrelinePieces) {
    const Street st = TestStreet();
    EXPECT_TRUE(st.ToWorld(30, 0).isApprox(Eigen::Vector2d(30, 0)));
    EXPECT_TRUE(st.ToWorld(30, 2).isApprox(Eigen::Vector2d(30, 2)));  // d is to the left
    // 45 degrees into the 35 m left turn that starts after 60 m: the circle's centre is (60, 35).
    const double eighth = 35 * M_PI / 4;
    const double r = 35 / std::sqrt(2.0);
    EXPECT_TRUE(st.ToWorld(60 + eighth, 0).isApprox(Eigen::Vector2d(60 + r, 35 - r), 1e-9));
    EXPECT_NEAR(st.Heading(60 + eighth), M_PI / 4, 1e-12);
    EXPECT_NEAR(st.Heading(1000), 80 * M_PI / 180, 1e-12);
    // Arclength is preserved: consecutive points 0.1 m apart along s are 0.1 m apart in xy.
    for (double s = -50; s < 280; s += 7.3) {
        EXPECT_NEAR((st.ToWorld(s + 0.1, 0) - st.ToWorld(s, 0)).norm(), 0.1, 1e-6) << s;
    }
}

TEST(Street, FromWorldInvertsToWorld) {
    const Street st = TestStreet();
    Rng rng(5);
    for (int n = 0; n < 2000; ++n) {
        const double s = rng.Uniform(-90, 290);
        const double d = rng.Uniform(-25, 25);
        const StreetPoint p = st.FromWorld(st.ToWorld(s, d));
        EXPECT_NEAR(p.s, s, 1e-6) << s << " " << d;
        EXPECT_NEAR(p.d, d, 1e-6) << s << " " << d;
    }
}

TEST(Street, GroundLabelsFollowTheCrossSection) {
    const Street st = TestStreet();
    const auto label = [&](double s, double d) { return st.GroundLabel(st.ToWorld(s, d)); };
    EXPECT_EQ(label(10, -1.75), 40);  // road
    EXPECT_EQ(label(10, 0.0), 60);    // centre line
    EXPECT_EQ(label(1.0, -3.5), 60);  // dashed divider, on a dash (s mod 9 < 3)
    EXPECT_EQ(label(5.0, -3.5), 40);  // between dashes
    EXPECT_EQ(label(10, -11.0), 48);  // sidewalk
    const std::uint16_t outer = label(10, -20.0);
    EXPECT_TRUE(outer == 72 || outer == 49) << outer;
    EXPECT_TRUE(label(-90, -8.25) == 44 || label(-90, -8.25) == 48);
    EXPECT_EQ(label(90, -8.25), 48);  // no parking in the turn
}

TEST(Street, SuburbGroundLabelsFollowItsCrossSection) {
    const Street st = TestStreet("suburb");
    const auto label = [&](double s, double d) { return st.GroundLabel(st.ToWorld(s, d)); };
    EXPECT_EQ(label(10, -1.75), 40);  // road: one lane each way
    EXPECT_EQ(label(10, 1.75), 40);
    EXPECT_EQ(label(1.0, 0.0), 60);  // dashed centre line, on a dash (s mod 9 < 3)
    EXPECT_EQ(label(5.0, 0.0), 40);  // between dashes
    EXPECT_EQ(label(10, -5.0), st.HasParking(10, -1) ? 44 : 72);  // a parking bay or a verge
    EXPECT_EQ(label(10, -6.5), 48);                               // sidewalk
    EXPECT_EQ(label(10, -6.5), label(10, 6.5));
    EXPECT_EQ(label(90, -5.0), 72);  // no bays in the turn: a verge
    // Bays of 12 m in every 35 m on each side: a 35 m stretch of the right side has 12 m of them.
    int bay = 0;
    for (double s = -60.0; s < -25.0; s += 0.25) bay += label(s, -5.0) == 44 ? 1 : 0;
    EXPECT_EQ(bay, 48);
    // Front gardens (terrain) beyond the sidewalk, crossed by 3 m driveways (other-ground) that
    // reach 6 m into the plot.
    int driveway = 0;
    for (double s = 100.0; s < 147.0; s += 0.25) {
        const std::uint16_t g = label(s + 120.0, -10.0);
        EXPECT_TRUE(g == 72 || g == 49) << s;
        driveway += g == 49 ? 1 : 0;
        if (g == 49) {
            EXPECT_EQ(label(s + 120.0, -14.5), 72) << s;
        }
    }
    EXPECT_EQ(driveway, 12);
}

}  // namespace
}  // namespace occ::synth

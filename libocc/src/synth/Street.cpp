#include "occ/synth/Street.hpp"

#include <algorithm>
#include <cmath>

namespace occ::synth {

Street::Street(const StreetConfig& config, double s_min, double s_max)
    : suburb_(config.layout == "suburb"),
      l1_(config.straight_before),
      r_(config.turn_radius),
      theta_(config.turn_angle_deg * M_PI / 180.0),
      arc_(config.turn_radius * config.turn_angle_deg * M_PI / 180.0),
      s_min_(s_min),
      s_max_(s_max),
      arc_center_(config.straight_before, config.turn_radius),
      end_(arc_center_ + r_ * Eigen::Vector2d(std::sin(theta_), -std::cos(theta_))) {}

double Street::Heading(double s) const {
    if (s <= l1_) return 0.0;
    if (s >= l1_ + arc_) return theta_;
    return (s - l1_) / r_;
}

Eigen::Vector2d Street::ToWorld(double s, double d) const {
    const double h = Heading(s);
    const Eigen::Vector2d normal(-std::sin(h), std::cos(h));
    Eigen::Vector2d c;
    if (s <= l1_) {
        c = {s, 0.0};
    } else if (s >= l1_ + arc_) {
        c = end_ + (s - l1_ - arc_) * Eigen::Vector2d(std::cos(theta_), std::sin(theta_));
    } else {
        const double phi = (s - l1_) / r_;
        c = arc_center_ + r_ * Eigen::Vector2d(std::sin(phi), -std::cos(phi));
    }
    return c + d * normal;
}

StreetPoint Street::FromWorld(const Eigen::Vector2d& q) const {
    // Candidates on each of the three pieces; keep the nearest centreline point.
    StreetPoint best;
    double best_dist = INFINITY;
    const auto consider = [&](double s) {
        const Eigen::Vector2d c = ToWorld(s, 0.0);
        const double dist = (q - c).norm();
        if (dist < best_dist) {
            best_dist = dist;
            const double h = Heading(s);
            best = {s, (q - c).dot(Eigen::Vector2d(-std::sin(h), std::cos(h)))};
        }
    };
    consider(std::min(q.x(), l1_));
    const Eigen::Vector2d v = q - arc_center_;
    double phi = std::atan2(v.x(), -v.y());
    phi = std::clamp(phi, 0.0, theta_);
    consider(l1_ + r_ * phi);
    consider(l1_ + arc_ +
             std::max(0.0, (q - end_).dot(Eigen::Vector2d(std::cos(theta_), std::sin(theta_)))));
    return best;
}

bool Street::HasParking(double s, int side) const {
    if (InTurn(s - 8.0) || InTurn(s + 8.0) || InTurn(s)) return false;  // no parking in the turn
    // city: parking in stretches of 60 m out of every 80 m, offset per side. suburb: bays of 12 m
    // (two cars) out of every 35 m, grass verges between them.
    const double period = suburb_ ? 35.0 : 80.0;
    const double phase = std::fmod(s - s_min_ + (side > 0 ? (suburb_ ? 17.0 : 30.0) : 0.0), period);
    return phase < (suburb_ ? 12.0 : 60.0);
}

bool Street::Driveway(double s, int side) const {
    // 3 m wide, one every 47 m on each side, offset between the sides.
    const double phase = std::fmod(std::fmod(s + (side > 0 ? 23.0 : 0.0), 47.0) + 47.0, 47.0);
    return phase < 3.0;
}

std::uint16_t Street::GroundLabel(const Eigen::Vector2d& xy) const {
    const StreetPoint p = FromWorld(xy);
    const double ad = std::abs(p.d);
    const int side = p.d >= 0.0 ? 1 : -1;
    const CrossSection& x = Section();
    constexpr double kHalfLine = 0.075;
    if (suburb_) {
        if (ad < x.road_half) {
            // One lane each way: a dashed centre line.
            const bool dash = std::fmod(std::fmod(p.s, 9.0) + 9.0, 9.0) < 3.0;
            return ad < kHalfLine && dash ? 60 : 40;
        }
        if (ad < x.parking_outer) return HasParking(p.s, side) ? 44 : 72;  // bay or grass verge
        if (ad < x.sidewalk_outer) return 48;
        // Front gardens (terrain), crossed by paved driveways (other-ground).
        return Driveway(p.s, side) && ad < x.sidewalk_outer + kDrivewayLength ? 49 : 72;
    }
    if (ad < x.road_half) {
        if (ad < kHalfLine) return 60;  // solid centre line
        const bool dash = std::fmod(std::fmod(p.s, 9.0) + 9.0, 9.0) < 3.0;
        if (std::abs(ad - x.lane) < kHalfLine && dash) return 60;  // dashed lane divider
        return 40;
    }
    if (ad < x.parking_outer) return HasParking(p.s, side) ? 44 : 48;
    if (ad < x.sidewalk_outer) return 48;
    // Beyond the sidewalk: terrain, with paved plazas (other-ground) in some stretches.
    const double phase = std::fmod(std::fmod(p.s + (side > 0 ? 40.0 : 0.0), 110.0) + 110.0, 110.0);
    return phase < 18.0 ? 49 : 72;
}

double EgoArclength(const EgoConfig& ego, double t) {
    return ego.start_s + ego.speed * t +
           ego.speed_wobble * std::sin(2.0 * M_PI * t / ego.wobble_period);
}

}  // namespace occ::synth

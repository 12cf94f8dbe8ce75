#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "occ/synth/SynthConfig.hpp"

namespace occ::synth {

/// A point of the street's centreline frame: arclength s, lateral offset d (positive to the left).
struct StreetPoint {
    double s = 0.0;
    double d = 0.0;
};

/// Where things stand across the street, |d| in metres, on each side.
struct CrossSection {
    double lane;            ///< lane width
    double road_half;       ///< the road's edge
    double parking_outer;   ///< outer edge of the parking strip or bay (suburb: or grass verge)
    double sidewalk_outer;  ///< outer edge of the sidewalk
    double parked;          ///< where parked vehicles stand (centre)
};

/// The street centreline (straight, constant-radius left turn, straight) and its cross-section,
/// by layout. city: road |d| < 7 (two lanes each way), parking strips, sidewalks, then terrain or
/// other-ground. suburb: road |d| < 3.5 (one lane each way), parking bays or grass verges,
/// sidewalks, then front gardens (terrain). Immutable; thread-safe.
class Street {
  public:
    static constexpr CrossSection kCity{3.5, 7.0, 9.5, 12.5, 8.25};
    static constexpr CrossSection kSuburb{3.5, 3.5, 5.7, 8.0, 4.6};
    static constexpr double kDrivewayLength = 6.0;  ///< suburb: metres from the sidewalk

    Street(const StreetConfig& config, double s_min, double s_max);

    /// World xy of (s, d).
    Eigen::Vector2d ToWorld(double s, double d) const;
    /// Heading (radians, world) of the centreline at s.
    double Heading(double s) const;
    /// The centreline frame coordinates of a world xy (nearest centreline point).
    StreetPoint FromWorld(const Eigen::Vector2d& xy) const;
    /// Raw semantic id of the ground at world xy (road, lane-marking, parking, sidewalk, terrain,
    /// other-ground).
    std::uint16_t GroundLabel(const Eigen::Vector2d& xy) const;

    double SMin() const { return s_min_; }
    double SMax() const { return s_max_; }
    /// Whether s lies in a stretch with a parking strip on the given side (+1 left, -1 right).
    bool HasParking(double s, int side) const;
    /// Whether (s, side) crosses a suburb driveway (other-ground from the sidewalk into the plot).
    bool Driveway(double s, int side) const;
    /// Whether s lies in the turn.
    bool InTurn(double s) const { return s > l1_ && s < l1_ + arc_; }
    double TurnRadius() const { return r_; }
    bool Suburb() const { return suburb_; }
    const CrossSection& Section() const { return suburb_ ? kSuburb : kCity; }

  private:
    bool suburb_;   // layout
    double l1_;     // straight before the turn
    double r_;      // turn radius
    double theta_;  // turn angle, radians
    double arc_;    // r * theta
    double s_min_;
    double s_max_;
    Eigen::Vector2d arc_center_;
    Eigen::Vector2d end_;  // centreline point where the turn ends
};

/// Arclength of the ego vehicle at time t: start + speed * t + a slow sinusoidal lead / lag.
double EgoArclength(const EgoConfig& ego, double t);

}  // namespace occ::synth

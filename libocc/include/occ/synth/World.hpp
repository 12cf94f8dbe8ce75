#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "occ/core/Random.hpp"
#include "occ/synth/Geometry.hpp"
#include "occ/synth/Street.hpp"
#include "occ/synth/SynthConfig.hpp"

namespace occ::synth {

/// How an object moves along the street.
enum class Motion : std::uint8_t {
    kStatic,    ///< never moves
    kConstant,  ///< constant speed along the street from `start_time` on
    kFollowEgo  ///< keeps a fixed gap to the ego vehicle (moves at the ego's speed)
};

/// A thing with an instance id: a vehicle, person or bicyclist, parked or moving. Its parts are in
/// the object frame (x forward, y left, z up, origin on the ground under its centre).
struct Object {
    std::uint16_t instance = 0;         ///< persistent instance id (> 0)
    std::string kind;                   ///< "car", "truck", "bus", "person", ...
    std::uint16_t static_semantic = 0;  ///< raw id while standing still (10 car, 30 person, ...)
    std::uint16_t moving_semantic = 0;  ///< raw id while moving (252..259); 0 if it never moves
    std::vector<Primitive> parts;       ///< object frame; semantic/instance filled at posing time
    Motion motion = Motion::kStatic;
    double s0 = 0.0;           ///< arclength at t = 0 (kFollowEgo: gap to the ego)
    double d = 0.0;            ///< lateral offset, metres (positive left)
    double speed = 0.0;        ///< m/s along s (negative: against the street direction)
    double start_time = 0.0;   ///< seconds; kConstant objects stand still before it
    bool facing_back = false;  ///< faces -s (oncoming traffic, some parked cars)

    /// Half extents and centre of the object-frame bounding box of the parts.
    Eigen::Vector3d box_center = Eigen::Vector3d::Zero();
    Eigen::Vector3d box_half = Eigen::Vector3d::Zero();
};

/// An object at one instant: its world pose and whether it moves then.
struct ObjectState {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< object frame -> world
    bool moving = false;
    std::uint16_t semantic = 0;  ///< static_semantic or moving_semantic
};

/// The whole synthetic world: static scenery (world-frame primitives, instance 0 except parked
/// things) and objects. Deterministic from the seed; immutable; thread-safe.
class World {
  public:
    /// Builds the world along `street` for a drive of `duration` seconds.
    World(const SynthConfig& config, std::uint64_t seed, const Street& street, double duration);

    const std::vector<Primitive>& Scenery() const { return scenery_; }
    const std::vector<Object>& Objects() const { return objects_; }

    /// State of object `o` at time t (seconds).
    ObjectState StateAt(const Object& o, double t) const;
    /// Every primitive at time t, in the world frame: scenery, then the parts of every object.
    std::vector<Primitive> PrimitivesAt(double t) const;

  private:
    void AddScenery(Rng& rng);
    void AddSuburbScenery(Rng& rng);
    void AddStreetFurniture(Rng& rng, int side);
    void AddPlot(Rng& rng, int side, double s, double len, bool hedge, bool house);
    void AddTree(std::uint16_t crown_semantic, double s, double d, double trunk_r, double crown_r,
                 double crown_bottom, double crown_half_z);
    void AddRow(std::uint16_t semantic, int side, double s0, double s1, double d_inner,
                double thickness, double height);
    void AddParked(Rng& rng);
    void AddTraffic(Rng& rng, double duration);
    Object& NewObject(const std::string& kind, std::uint16_t static_semantic,
                      std::uint16_t moving_semantic);
    void PlaceBox(std::uint16_t semantic, double s, double d, Eigen::Vector3d half, double z_bottom,
                  double yaw_offset = 0.0);

    SynthConfig config_;
    Street street_;
    std::vector<Primitive> scenery_;
    std::vector<Object> objects_;
};

}  // namespace occ::synth

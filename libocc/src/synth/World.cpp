#include "occ/synth/World.hpp"

#include <algorithm>
#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::synth {

namespace {

constexpr double kPi = 3.14159265358979323846;

Primitive Box(double cx, double cy, double cz, double hx, double hy, double hz) {
    Primitive p;
    p.shape = Shape::kBox;
    p.center = {cx, cy, cz};
    p.half = {hx, hy, hz};
    return p;
}

Primitive Cylinder(double cx, double cy, double z0, double z1, double r) {
    Primitive p;
    p.shape = Shape::kCylinder;
    p.center = {cx, cy, 0.5 * (z0 + z1)};
    p.half = {r, r, 0.5 * (z1 - z0)};
    return p;
}

Primitive Ellipsoid(const Eigen::Vector3d& c, const Eigen::Vector3d& r) {
    Primitive p;
    p.shape = Shape::kEllipsoid;
    p.center = c;
    p.half = r;
    return p;
}

// Object-frame parts of each kind of thing, sizes jittered by up to +-5 %.
std::vector<Primitive> PartsOf(const std::string& kind, Rng& rng) {
    const double k = rng.Uniform(0.95, 1.05);
    if (kind == "car") {
        return {
            Box(0, 0, 0.25 + 0.425 * k, 2.15 * k, 0.9 * k, 0.425 * k),                   // body
            Box(-0.3 * k, 0, 0.25 + 0.85 * k + 0.28 * k, 1.15 * k, 0.8 * k, 0.28 * k)};  // cabin
    }
    if (kind == "truck") {
        return {Box(3.1 * k, 0, 0.35 + 1.3 * k, 1.1 * k, 1.2 * k, 1.3 * k),     // cab
                Box(-1.0 * k, 0, 0.45 + 1.7 * k, 3.0 * k, 1.23 * k, 1.7 * k)};  // cargo box
    }
    if (kind == "bus") return {Box(0, 0, 0.3 + 1.6 * k, 6.0 * k, 1.27 * k, 1.6 * k)};
    if (kind == "other-vehicle") return {Box(0, 0, 0.3 + 1.1 * k, 2.6 * k, 1.0 * k, 1.1 * k)};
    if (kind == "person") return {Cylinder(0, 0, 0.0, 1.75 * k, 0.25 * k)};
    if (kind == "bicyclist") {
        return {Box(0, 0, 0.3 + 0.35 * k, 0.87 * k, 0.25, 0.35 * k),
                Cylinder(-0.1, 0, 0.3 + 0.7 * k, 1.8 * k, 0.22 * k)};
    }
    if (kind == "bicycle") return {Box(0, 0, 0.5 * k, 0.85 * k, 0.25, 0.5 * k)};
    if (kind == "motorcycle") return {Box(0, 0, 0.15 + 0.5 * k, 1.05 * k, 0.4, 0.5 * k)};
    Fail("synthetic world: unknown object kind '", kind, "'");
}

// Footprints (s, d, half_s, half_d) already taken by static things on the sidewalk edges.
struct Footprint {
    double s, d, hs, hd;
};

bool Overlaps(const std::vector<Footprint>& taken, const Footprint& f) {
    return std::any_of(taken.begin(), taken.end(), [&](const Footprint& t) {
        return std::abs(t.s - f.s) < t.hs + f.hs + 0.2 && std::abs(t.d - f.d) < t.hd + f.hd + 0.2;
    });
}

}  // namespace

World::World(const SynthConfig& config, std::uint64_t seed, const Street& street, double duration)
    : config_(config), street_(street) {
    // Separate streams so that changing the traffic does not move the scenery.
    Rng scenery_rng(CounterHash(seed, 1));
    Rng parked_rng(CounterHash(seed, 2));
    Rng traffic_rng(CounterHash(seed, 3));
    if (street_.Suburb()) {
        AddSuburbScenery(scenery_rng);
    } else {
        AddScenery(scenery_rng);
    }
    AddParked(parked_rng);
    AddTraffic(traffic_rng, duration);
    for (Object& o : objects_) {
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY);
        Eigen::Vector3d hi = -lo;
        for (const Primitive& p : o.parts) {
            const double r = p.FootprintRadius();
            const Eigen::Vector3d h =
                p.shape == Shape::kBox ? p.half : Eigen::Vector3d(r, r, p.half.z());
            lo = lo.cwiseMin(p.center - h);
            hi = hi.cwiseMax(p.center + h);
        }
        o.box_center = 0.5 * (lo + hi);
        o.box_half = 0.5 * (hi - lo);
    }
}

void World::PlaceBox(std::uint16_t semantic, double s, double d, Eigen::Vector3d half,
                     double z_bottom, double yaw_offset) {
    const Eigen::Vector2d xy = street_.ToWorld(s, d);
    Primitive p = Box(xy.x(), xy.y(), z_bottom + half.z(), half.x(), half.y(), half.z());
    p.yaw = street_.Heading(s) + yaw_offset;
    p.semantic = semantic;
    scenery_.push_back(p);
}

void World::AddScenery(Rng& rng) {
    const SceneryConfig& sc = config_.scenery;
    const double s_min = street_.SMin();
    const double s_max = street_.SMax();
    for (const int side : {-1, 1}) {
        // Buildings (50) from |d| = 14, with gaps holding a fence (51) or bushes (70).
        for (double s = s_min; s < s_max;) {
            const bool inner_turn = side > 0 && street_.InTurn(s);
            const double len = inner_turn ? rng.Uniform(6.0, 9.0) : rng.Uniform(10.0, 24.0);
            if (rng.Bernoulli(sc.building_gap_prob)) {
                const double gap = rng.Uniform(4.0, 9.0);
                if (rng.Bernoulli(0.5)) {
                    PlaceBox(51, s + gap / 2, side * 13.6, {gap / 2, 0.05, 0.7}, 0.0);
                } else {
                    for (double b = s + 1.0; b < s + gap - 1.0; b += 2.2) {
                        const Eigen::Vector2d xy =
                            street_.ToWorld(b, side * rng.Uniform(14.5, 16.0));
                        const double r = rng.Uniform(0.9, 1.5);
                        Primitive bush = Ellipsoid({xy.x(), xy.y(), 0.6 * r}, {r, r, 0.9 * r});
                        bush.semantic = 70;
                        scenery_.push_back(bush);
                    }
                }
                s += gap;
                continue;
            }
            const double depth = rng.Uniform(7.0, 11.0);
            const double height = rng.Uniform(5.0, 16.0);
            // In the turn, a building of centreline length `len` spans (R - d) / R times that at
            // its own offset: longer on the outer side, shorter on the inner one.
            const double stretch = street_.InTurn(s + len / 2)
                                       ? 1.0 - side * (14.0 + depth / 2) / street_.TurnRadius()
                                       : 1.0;
            PlaceBox(50, s + len / 2, side * (14.0 + depth / 2),
                     {stretch * len / 2, depth / 2, height / 2}, 0.0);
            s += len + rng.Uniform(0.0, 0.6);
        }
        std::vector<Footprint> taken;
        // Trees: trunk (71) and crown (70) at |d| = 12.
        for (double s = s_min + rng.Uniform(0.0, sc.tree_spacing); s < s_max;
             s += sc.tree_spacing * rng.Uniform(0.6, 1.4)) {
            const Eigen::Vector2d xy = street_.ToWorld(s, side * 12.0);
            const double r = rng.Uniform(0.15, 0.25);
            const double cr = rng.Uniform(1.8, 2.8);
            const double cz = rng.Uniform(1.2, 1.8);
            // The crown starts above 2.3 m, over the heads of people on the sidewalk; the trunk
            // reaches the crown's centre.
            const double h = 2.3 + cz + rng.Uniform(0.0, 0.6);
            Primitive trunk = Cylinder(xy.x(), xy.y(), 0.0, h, r);
            trunk.semantic = 71;
            scenery_.push_back(trunk);
            Primitive crown = Ellipsoid({xy.x(), xy.y(), h}, {cr, cr, cz});
            crown.semantic = 70;
            scenery_.push_back(crown);
            taken.push_back({s, side * 12.0, r, r});
        }
        // Poles (80) at |d| = 9.8, some with a traffic sign (81) facing the traffic.
        for (double s = s_min + rng.Uniform(0.0, sc.pole_spacing); s < s_max;
             s += sc.pole_spacing * rng.Uniform(0.7, 1.3)) {
            const Eigen::Vector2d xy = street_.ToWorld(s, side * 9.8);
            Primitive pole = Cylinder(xy.x(), xy.y(), 0.0, rng.Uniform(5.0, 7.5), 0.1);
            pole.semantic = 80;
            scenery_.push_back(pole);
            if (rng.Bernoulli(sc.sign_prob)) {
                PlaceBox(81, s, side * 9.55, {0.03, 0.35, 0.35}, rng.Uniform(2.2, 2.8));
            }
        }
        // Other objects (99: bins, boxes) just beyond the sidewalk.
        for (double s = s_min + rng.Uniform(0.0, sc.other_object_spacing); s < s_max;
             s += sc.other_object_spacing * rng.Uniform(0.5, 1.5)) {
            const Footprint f{s, side * 13.25, 0.25, 0.25};
            if (Overlaps(taken, f)) continue;
            taken.push_back(f);
            PlaceBox(99, s, side * 13.25, {0.25, 0.25, 0.5}, 0.0);
        }
    }
}

void World::AddTree(std::uint16_t crown_semantic, double s, double d, double trunk_r,
                    double crown_r, double crown_bottom, double crown_half_z) {
    const Eigen::Vector2d xy = street_.ToWorld(s, d);
    // The trunk (71) reaches the crown's centre.
    const double cz = crown_bottom + crown_half_z;
    Primitive trunk = Cylinder(xy.x(), xy.y(), 0.0, cz, trunk_r);
    trunk.semantic = 71;
    scenery_.push_back(trunk);
    Primitive crown = Ellipsoid({xy.x(), xy.y(), cz}, {crown_r, crown_r, crown_half_z});
    crown.semantic = crown_semantic;
    scenery_.push_back(crown);
}

void World::AddRow(std::uint16_t semantic, int side, double s0, double s1, double d_inner,
                   double thickness, double height) {
    // Pieces of at most 4 m follow the turn's curve (a longer straight box would cut across the
    // sidewalk); driveways leave a gap.
    double a = s0;
    while (a < s1) {
        while (a < s1 && street_.Driveway(a, side)) a += 0.25;
        double b = a;
        while (b < s1 && b - a < 4.0 && !street_.Driveway(b, side)) b += 0.25;
        b = std::min(b, s1);
        if (b - a >= 0.5) {
            const double d = d_inner + thickness / 2;
            const double stretch =
                street_.InTurn(0.5 * (a + b)) ? 1.0 - side * d / street_.TurnRadius() : 1.0;
            PlaceBox(semantic, 0.5 * (a + b), side * d,
                     {stretch * (b - a) / 2, thickness / 2, height / 2}, 0.0);
        }
        a = b;
    }
}

void World::AddSuburbScenery(Rng& rng) {
    const SceneryConfig& sc = config_.scenery;
    const double s_min = street_.SMin();
    const double s_max = street_.SMax();
    // Which plots have a hedge and which a house: shares hedge_prob and house_prob spread evenly
    // along the street (a low-discrepancy sequence with a random phase), so that a 20 s drive sees
    // them in those shares rather than in a run of luck.
    const auto every = [](double p, double phase, int k) {
        return std::floor((k + 1) * p + phase) > std::floor(k * p + phase);
    };
    for (const int side : {-1, 1}) {
        AddStreetFurniture(rng, side);
        const double hedge_phase = rng.Uniform();
        const double house_phase = rng.Uniform();
        // Plots along the sidewalk, shorter on the inner side of the turn.
        int k = 0;
        for (double s = s_min; s < s_max; ++k) {
            const bool inner_turn = side > 0 && street_.InTurn(s);
            const double len = inner_turn ? rng.Uniform(9.0, 13.0) : rng.Uniform(14.0, 24.0);
            AddPlot(rng, side, s, std::min(len, s_max - s), every(sc.hedge_prob, hedge_phase, k),
                    every(sc.house_prob, house_phase, k));
            s += len;
        }
    }
}

void World::AddStreetFurniture(Rng& rng, int side) {
    const SceneryConfig& sc = config_.scenery;
    const CrossSection& x = street_.Section();
    const double s_min = street_.SMin();
    const double s_max = street_.SMax();
    // Street trees in the grass verges between the parking bays, at the verge's outer edge so
    // that their crowns stay off the road; shrubs (70) in beds between them.
    const double verge = x.parking_outer - 0.6;
    const auto in_verge = [&](double s) {
        return !street_.HasParking(s - 3.0, side) && !street_.HasParking(s, side) &&
               !street_.HasParking(s + 3.0, side);
    };
    for (double s = s_min + rng.Uniform(0.0, sc.tree_spacing); s < s_max;
         s += sc.tree_spacing * rng.Uniform(0.6, 1.4)) {
        const double trunk_r = rng.Uniform(0.1, 0.18);
        const double crown_r = rng.Uniform(1.4, 1.9);
        const double bottom = rng.Uniform(2.4, 3.0);
        const double half_z = rng.Uniform(1.2, 1.8);
        if (in_verge(s)) AddTree(70, s, side * verge, trunk_r, crown_r, bottom, half_z);
    }
    for (double s = s_min + rng.Uniform(0.0, 4.0); s < s_max; s += rng.Uniform(2.5, 5.0)) {
        const double r = rng.Uniform(0.5, 0.8);
        const double h = rng.Uniform(0.7, 1.1);
        if (!in_verge(s) || !rng.Bernoulli(sc.shrub_prob)) continue;
        const Eigen::Vector2d xy = street_.ToWorld(s, side * (x.road_half + 0.3 + r));
        Primitive shrub = Ellipsoid({xy.x(), xy.y(), 0.5 * h}, {r, r, 0.5 * h + 0.1});
        shrub.semantic = 70;
        scenery_.push_back(shrub);
    }
    // Poles (80) at the sidewalk's inner edge, some with a traffic sign (81) over the sidewalk.
    for (double s = s_min + rng.Uniform(0.0, sc.pole_spacing); s < s_max;
         s += sc.pole_spacing * rng.Uniform(0.7, 1.3)) {
        const Eigen::Vector2d xy = street_.ToWorld(s, side * (x.parking_outer + 0.3));
        Primitive pole = Cylinder(xy.x(), xy.y(), 0.0, rng.Uniform(5.0, 7.5), 0.1);
        pole.semantic = 80;
        scenery_.push_back(pole);
        if (rng.Bernoulli(sc.sign_prob)) {
            PlaceBox(81, s, side * (x.parking_outer + 0.55), {0.03, 0.35, 0.35},
                     rng.Uniform(2.2, 2.8));
        }
    }
    // Bins (99) on the sidewalk's outer edge, out of the walkers' way.
    for (double s = s_min + rng.Uniform(0.0, sc.other_object_spacing); s < s_max;
         s += sc.other_object_spacing * rng.Uniform(0.5, 1.5)) {
        if (street_.Driveway(s, side)) continue;
        PlaceBox(99, s, side * (x.sidewalk_outer - 0.25), {0.3, 0.2, 0.5}, 0.0);
    }
}

void World::AddPlot(Rng& rng, int side, double s, double len, bool hedge, bool house) {
    const SceneryConfig& sc = config_.scenery;
    const double front = street_.Section().sidewalk_outer;  // the plot's boundary
    // The boundary: a hedge (70) or a fence (51) along the sidewalk, open at driveways.
    if (hedge) {
        AddRow(70, side, s, s + len, front, rng.Uniform(0.6, 0.9), rng.Uniform(1.0, 1.7));
    } else {
        AddRow(51, side, s, s + len, front, 0.08, rng.Uniform(1.0, 1.8));
    }
    // A fence between this plot and the previous one, from the boundary to the back.
    if (rng.Bernoulli(0.7)) {
        const double depth = rng.Uniform(8.0, 14.0);
        PlaceBox(51, s + 0.1, side * (front + 0.9 + depth / 2),
                 {0.04, depth / 2, rng.Uniform(0.5, 0.9)}, 0.0);
    }
    // The house (50), set back behind its front garden (terrain), or none: a garden.
    const double setback = front + rng.Uniform(3.5, 6.0);
    const double depth = rng.Uniform(8.0, 12.0);
    const double height = rng.Uniform(6.0, 10.0);
    const double side_gap = rng.Uniform(3.0, 6.0);
    const double mid = s + len / 2;
    const double garden_end = house ? setback : front + 9.0;
    if (house && len - side_gap > 4.0) {
        const double d = setback + depth / 2;
        const double stretch = street_.InTurn(mid) ? 1.0 - side * d / street_.TurnRadius() : 1.0;
        PlaceBox(50, mid, side * d, {stretch * (len - side_gap) / 2, depth / 2, height / 2}, 0.0);
    }
    // The front garden's things, from |d| = front + 2.2 (clear of the hedge and of persons
    // standing at front + 1.5) to the house, each in its own stretch of the plot.
    const double g0 = front + 2.2;
    const int slots = std::max(1, static_cast<int>(len / 5.0));
    const double slot_len = len / slots;
    for (int k = 0; k < slots; ++k) {
        const double cs = s + (k + 0.5) * slot_len;
        const double u = rng.Uniform();
        const double room = garden_end - g0;
        if (u < sc.garden_tree_prob && room > 1.0) {
            AddTree(70, cs, side * (g0 + rng.Uniform(0.5, std::max(0.6, room - 0.5))),
                    rng.Uniform(0.12, 0.2), rng.Uniform(2.0, 3.0), rng.Uniform(2.1, 2.6),
                    rng.Uniform(1.4, 2.2));
        } else if (u < sc.garden_tree_prob + sc.unlabeled_prob && room > 2.2) {
            const double hd = rng.Uniform(0.8, 1.1);
            PlaceBox(
                0, cs, side * (g0 + hd + rng.Uniform(0.0, room - 2.0 * hd)),
                {std::min(slot_len / 2 - 0.3, rng.Uniform(1.0, 1.8)), hd, rng.Uniform(1.1, 1.4)},
                0.0);
        } else {
            const double r = rng.Uniform(0.6, 1.2);
            const Eigen::Vector2d xy = street_.ToWorld(
                cs, side * (g0 + r + rng.Uniform(0.0, std::max(0.0, room - 2 * r))));
            Primitive bush = Ellipsoid({xy.x(), xy.y(), 0.5 * r}, {r, r, 0.8 * r});
            bush.semantic = 70;
            scenery_.push_back(bush);
        }
    }
    // Behind the house: the back garden's trees, seen between the houses and far off.
    const double behind = house ? setback + depth : garden_end;
    const int back = rng.Bernoulli(0.5) ? 2 : 1;
    for (int k = 0; k < back; ++k) {
        const double at = s + len * rng.Uniform(0.15, 0.85);
        const double r = rng.Uniform(2.5, 4.0);
        const double d = behind + r + rng.Uniform(0.5, 2.0);
        const double trunk_r = rng.Uniform(0.2, 0.35);
        const double bottom = rng.Uniform(1.2, 3.0);
        const double half_z = rng.Uniform(2.0, 3.5);
        // Not past the turn's centre on its inner side.
        if (side > 0 && street_.InTurn(at) && d + r > street_.TurnRadius() - 3.0) continue;
        AddTree(70, at, side * d, trunk_r, r, bottom, half_z);
    }
}

Object& World::NewObject(const std::string& kind, std::uint16_t static_semantic,
                         std::uint16_t moving_semantic) {
    Object o;
    o.instance = static_cast<std::uint16_t>(objects_.size() + 1);
    o.kind = kind;
    o.static_semantic = static_semantic;
    o.moving_semantic = moving_semantic;
    objects_.push_back(o);
    return objects_.back();
}

void World::AddParked(Rng& rng) {
    const SceneryConfig& sc = config_.scenery;
    bool truck_parked = false;
    bool van_parked = false;
    for (const int side : {-1, 1}) {
        for (double s = street_.SMin() + 4.0; s < street_.SMax() - 4.0;
             s += sc.parked_car_spacing) {
            if (!street_.HasParking(s, side) || !rng.Bernoulli(sc.parked_car_prob)) continue;
            const double u = rng.Uniform();
            Object* o = nullptr;
            if (!truck_parked && side < 0 && u < 0.08 && !street_.Suburb()) {  // too wide for a bay
                o = &NewObject("truck", 18, 258);
                truck_parked = true;
                s += sc.parked_car_spacing;  // takes two slots
            } else if (!van_parked && side > 0 && u < 0.08) {
                o = &NewObject("other-vehicle", 20, 259);
                van_parked = true;
            } else if (u < 0.13) {
                o = &NewObject("motorcycle", 15, 255);
            } else if (u < 0.17) {
                o = &NewObject("bicycle", 11, 253);
            } else {
                o = &NewObject("car", 10, 252);
            }
            o->parts = PartsOf(o->kind, rng);
            o->motion = Motion::kStatic;
            o->s0 = s + (o->kind == "truck" ? sc.parked_car_spacing / 2 : 0.0);
            o->d = side * street_.Section().parked;
            o->facing_back = side > 0 ? rng.Bernoulli(0.8) : rng.Bernoulli(0.1);
        }
    }
}

namespace {

// Lateral offsets (d, metres) of the traffic's lanes and the walkers' lines, by layout.
struct Lanes {
    double ego;              // the ego's lane: cars at its speed
    double overtaking;       // faster cars of the ego's direction (city only)
    double bicyclists;       // bicyclists at the right edge of their lane
    double bicyclist_speed;  // m/s along s: city with the ego (which passes them), suburb oncoming
    double oncoming_inner;   // oncoming cars and trucks
    double oncoming_outer;   // oncoming buses, other vehicles and the starting cars
    double walk_forward;     // walkers towards +s (both sides)
    double walk_back;        // walkers towards -s
    double stand;            // persons standing still (0: none, they walk)
};

constexpr Lanes kCityLanes{-1.75, -5.0, -6.5, 4.5, 1.75, 5.25, 10.3, 11.2, 12.7};
// One lane each way: the slow oncoming vehicles share the inner lane, kept 0.3 m off the centre
// so that the widest (a bus) passes an oncoming bicyclist at the road's edge (|d| <= 3.45). The
// sidewalk is too narrow to stand on beside two walking lines and the gardens' fences could cut
// through a person placed at random: every suburb person walks.
constexpr Lanes kSuburbLanes{-1.75, 0.0, 3.2, -4.5, 1.6, 1.6, 6.55, 7.25, 0.0};

}  // namespace

void World::AddTraffic(Rng& rng, double duration) {
    const TrafficConfig& tc = config_.traffic;
    const double ego_s0 = EgoArclength(config_.ego, 0.0);
    const double v = config_.ego.speed;
    const bool suburb = street_.Suburb();
    const Lanes& lane = suburb ? kSuburbLanes : kCityLanes;
    const auto add = [&](const std::string& kind, std::uint16_t st, std::uint16_t mv, Motion motion,
                         double s0, double d, double speed) -> Object& {
        Object& o = NewObject(kind, st, mv);
        o.parts = PartsOf(kind, rng);
        o.motion = motion;
        o.s0 = s0;
        o.d = d;
        o.speed = speed;
        o.facing_back = speed < 0.0;
        return o;
    };
    // Ego lane (d = -1.75): cars at the ego's speed, alternately ahead and behind. In fused scans
    // they leave the longest trails.
    for (int k = 0; k < tc.same_speed_cars; ++k) {
        const double gap =
            (k % 2 == 0 ? 1.0 : -1.0) * (14.0 + 16.0 * (k / 2)) + rng.Uniform(-1.0, 1.0);
        add("car", 10, 252, Motion::kFollowEgo, gap, lane.ego, v);
    }
    // Left lane of the ego's direction (city, d = -5.0): faster cars that come from behind and
    // pass.
    for (int k = 0; k < tc.overtaking_cars; ++k) {
        add("car", 10, 252, Motion::kConstant, ego_s0 - 25.0 - 30.0 * k, lane.overtaking, v + 4.0);
    }
    // Bicyclists at the right edge of their lane: city d = -6.5, slower than the ego, which
    // passes them; suburb d = +3.2, oncoming.
    for (int k = 0; k < tc.bicyclists; ++k) {
        add("bicyclist", 31, 253, Motion::kConstant, ego_s0 + 25.0 + 35.0 * k, lane.bicyclists,
            lane.bicyclist_speed);
    }
    // Oncoming inner lane (city d = +1.75, suburb +1.6): cars, then trucks, at one lane speed.
    const double oncoming = -rng.Uniform(8.0, 11.0);
    int slot = 0;
    for (int k = 0; k < tc.oncoming_cars; ++k, ++slot) {
        add("car", 10, 252, Motion::kConstant, ego_s0 + 45.0 + 32.0 * slot, lane.oncoming_inner,
            oncoming);
    }
    for (int k = 0; k < tc.trucks; ++k, ++slot) {
        add("truck", 18, 258, Motion::kConstant, ego_s0 + 45.0 + 32.0 * slot, lane.oncoming_inner,
            oncoming);
    }
    // Oncoming outer lane (city d = +5.25), slower: bus and other vehicles, and upstream of them
    // cars that wait (parked id) and drive off part-way through the sequence. The suburb has one
    // oncoming lane: they queue behind the cars and trucks, at the same speed.
    const double slow_draw = -rng.Uniform(5.0, 7.0);
    const double slow = suburb ? oncoming : slow_draw;
    const double first = suburb ? 45.0 + 32.0 * slot : 40.0;
    const double spacing = suburb ? 32.0 : 30.0;
    slot = 0;
    for (int k = 0; k < tc.buses; ++k, ++slot) {
        add("bus", 13, 257, Motion::kConstant, ego_s0 + first + spacing * slot, lane.oncoming_outer,
            slow);
    }
    for (int k = 0; k < tc.other_vehicles; ++k, ++slot) {
        add("other-vehicle", 20, 259, Motion::kConstant, ego_s0 + first + spacing * slot,
            lane.oncoming_outer, slow);
    }
    for (int k = 0; k < tc.starting_cars; ++k, ++slot) {
        Object& o = add("car", 10, 252, Motion::kConstant, ego_s0 + first + spacing * slot,
                        lane.oncoming_outer, slow);
        o.start_time = duration * rng.Uniform(0.3, 0.5);
    }
    // Persons: walkers on two lines of each sidewalk (+s at walk_forward, -s at walk_back), and in
    // the city every fourth standing still at the sidewalk's outer edge, clear of trunks and bins.
    for (int k = 0; k < tc.persons; ++k) {
        const int side = k % 2 == 0 ? -1 : 1;
        const double s0 = ego_s0 + rng.Uniform(-10.0, 90.0);
        if (k % 4 == 3 && lane.stand > 0.0) {
            add("person", 30, 254, Motion::kStatic, s0, side * lane.stand, 0.0);
        } else if (k % 4 == 1) {
            add("person", 30, 254, Motion::kConstant, s0, side * lane.walk_back,
                -rng.Uniform(1.1, 1.5));
        } else {
            add("person", 30, 254, Motion::kConstant, s0, side * lane.walk_forward,
                rng.Uniform(1.1, 1.6));
        }
    }
    // Walkers on one line move at different speeds and could meet: give each line one speed.
    for (const double line :
         {-lane.walk_forward, lane.walk_forward, -lane.walk_back, lane.walk_back}) {
        double speed = 0.0;
        for (Object& o : objects_) {
            if (o.kind != "person" || o.d != line || o.motion != Motion::kConstant) continue;
            if (speed == 0.0) speed = o.speed;
            o.speed = speed;
        }
    }
}

ObjectState World::StateAt(const Object& o, double t) const {
    ObjectState st;
    double s = o.s0;
    switch (o.motion) {
        case Motion::kStatic:
            break;
        case Motion::kFollowEgo:
            s = EgoArclength(config_.ego, t) + o.s0;
            st.moving = true;
            break;
        case Motion::kConstant:
            s = o.s0 + o.speed * std::max(0.0, t - o.start_time);
            // Objects with start_time 0 move from the first scan on; later starters wait before.
            st.moving = o.speed != 0.0 && t >= o.start_time;
            break;
    }
    st.semantic = st.moving ? o.moving_semantic : o.static_semantic;
    const Eigen::Vector2d xy = street_.ToWorld(s, o.d);
    const double yaw = street_.Heading(s) + (o.facing_back ? kPi : 0.0);
    st.pose = Eigen::Translation3d(xy.x(), xy.y(), 0.0) *
              Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
    return st;
}

std::vector<Primitive> World::PrimitivesAt(double t) const {
    std::vector<Primitive> out = scenery_;
    for (const Object& o : objects_) {
        const ObjectState st = StateAt(o, t);
        const double yaw = std::atan2(st.pose.linear()(1, 0), st.pose.linear()(0, 0));
        for (Primitive p : o.parts) {
            p.center = st.pose * p.center;
            p.yaw += yaw;
            p.semantic = st.semantic;
            p.instance = o.instance;
            out.push_back(p);
        }
    }
    return out;
}

}  // namespace occ::synth

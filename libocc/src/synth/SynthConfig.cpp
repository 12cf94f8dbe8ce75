#include "occ/synth/SynthConfig.hpp"

#include <algorithm>
#include <cmath>
#include <variant>

#include "occ/core/DataPath.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/StrictYaml.hpp"

namespace occ::synth {

void SynthConfig::Validate() const {
    const auto positive = [&](double v, const char* field) {
        if (!(v > 0.0)) Fail("synth preset '", name, "': ", field, " must be positive, got ", v);
    };
    const auto unit = [&](double v, const char* field) {
        if (!(v >= 0.0 && v <= 1.0))
            Fail("synth preset '", name, "': ", field, " must be in [0, 1], got ", v);
    };
    if (scans <= 0) Fail("synth preset '", name, "': scans must be positive, got ", scans);
    if (lidar.beams < 1 || lidar.azimuth_steps < 1)
        Fail("synth preset '", name, "': lidar needs beams and steps");
    if (lidar.beams > 100000 || lidar.azimuth_steps > 100000)
        Fail("synth preset '", name, "': too many rays");
    if (!(lidar.elevation_max_deg > lidar.elevation_min_deg)) {
        Fail("synth preset '", name, "': elevation_max_deg must exceed elevation_min_deg");
    }
    positive(lidar.height, "lidar.height");
    positive(lidar.max_range, "lidar.max_range");
    positive(lidar.rate_hz, "lidar.rate_hz");
    if (lidar.min_range < 0.0 || lidar.min_range >= lidar.max_range) {
        Fail("synth preset '", name, "': lidar.min_range must be in [0, max_range)");
    }
    if (lidar.range_noise < 0.0) Fail("synth preset '", name, "': lidar.range_noise must be >= 0");
    unit(lidar.dropout, "lidar.dropout");
    unit(lidar.far_dropout, "lidar.far_dropout");
    unit(lidar.outlier_rate, "lidar.outlier_rate");
    positive(street.turn_radius, "street.turn_radius");
    if (street.turn_radius < 30.0)
        Fail("synth preset '", name, "': street.turn_radius must be >= 30 m");
    positive(street.margin, "street.margin");
    if (street.layout != "suburb" && street.layout != "city")
        Fail("synth preset '", name, "': street.layout must be suburb or city, got '",
             street.layout, "'");
    if (street.layout == "suburb" && traffic.overtaking_cars > 0)
        Fail("synth preset '", name,
             "': traffic.overtaking_cars needs a second lane each way (street.layout: city)");
    positive(ego.wobble_period, "ego.wobble_period");
    if (ego.speed < 0.0) Fail("synth preset '", name, "': ego.speed must be >= 0");
    if (std::abs(ego.speed_wobble * 2.0 * M_PI / ego.wobble_period) >= ego.speed &&
        ego.speed_wobble != 0.0) {
        Fail("synth preset '", name, "': ego.speed_wobble would make the ego drive backwards");
    }
    positive(scenery.parked_car_spacing, "scenery.parked_car_spacing");
    positive(scenery.tree_spacing, "scenery.tree_spacing");
    positive(scenery.pole_spacing, "scenery.pole_spacing");
    positive(scenery.other_object_spacing, "scenery.other_object_spacing");
    unit(scenery.parked_car_prob, "scenery.parked_car_prob");
    unit(scenery.sign_prob, "scenery.sign_prob");
    unit(scenery.building_gap_prob, "scenery.building_gap_prob");
    unit(scenery.hedge_prob, "scenery.hedge_prob");
    unit(scenery.house_prob, "scenery.house_prob");
    unit(scenery.shrub_prob, "scenery.shrub_prob");
    unit(scenery.garden_tree_prob, "scenery.garden_tree_prob");
    unit(scenery.unlabeled_prob, "scenery.unlabeled_prob");
    if (scenery.garden_tree_prob + scenery.unlabeled_prob > 1.0)
        Fail("synth preset '", name,
             "': scenery.garden_tree_prob + scenery.unlabeled_prob must be at most 1");
    if (camera.width < 8 || camera.height < 8 || camera.width > 8192 || camera.height > 8192)
        Fail("synth preset '", name, "': camera.width and camera.height must be in 8..8192");
    positive(camera.focal, "camera.focal");
    positive(camera.max_range, "camera.max_range");
    unit(camera.ambient, "camera.ambient");
    unit(camera.texture, "camera.texture");
    if (!(camera.sun_elevation_deg > 0.0 && camera.sun_elevation_deg < 90.0))
        Fail("synth preset '", name, "': camera.sun_elevation_deg must be in (0, 90)");
    for (const int* count :
         {&traffic.same_speed_cars, &traffic.overtaking_cars, &traffic.oncoming_cars,
          &traffic.starting_cars, &traffic.trucks, &traffic.buses, &traffic.other_vehicles,
          &traffic.persons, &traffic.bicyclists}) {
        if (*count < 0 || *count > 50)
            Fail("synth preset '", name, "': traffic counts must be in 0..50");
    }
}

namespace {

using Field = std::variant<int*, double*, bool*, std::string*>;

// A mapping of class name to a value read by `read`, e.g. reflectivity: {road: 0.12}.
template <typename Read>
void ReadClassMap(const YAML::Node& node, const std::string& file, const std::string& section,
                  Read&& read) {
    if (!node) return;
    if (!node.IsMap()) Fail(file, ": ", section, ": expected a mapping of class name to value");
    const ClassTable& classes = io::DefaultClassTable();
    for (const auto& entry : node) {
        const std::string cls = entry.first.as<std::string>();
        const auto it = std::find_if(classes.RawClasses().begin(), classes.RawClasses().end(),
                                     [&](const RawClass& r) { return r.name == cls; });
        if (it == classes.RawClasses().end())
            Fail(file, ": ", section, ": unknown class '", cls, "'");
        try {
            read(it->raw, entry.second);
        } catch (const YAML::Exception&) {
            Fail(file, ": ", section, ".", cls, ": ill-typed value '", YAML::Dump(entry.second),
                 "'");
        }
    }
}

// Reads a mapping into fields; any key not listed is an error (typos must not pass silently).
void ReadSection(const YAML::Node& node, const std::string& file, const std::string& section,
                 const std::vector<std::pair<const char*, Field>>& fields) {
    yaml::Fields f = yaml::Fields::Reader(node, {file, section});
    for (const auto& [key, target] : fields)
        std::visit([&, k = key](auto* t) { f(k, *t); }, target);
    f.Close();
}

}  // namespace

SynthConfig LoadSynthPreset(const std::string& name_or_path) {
    const bool is_path =
        name_or_path.find('/') != std::string::npos ||
        (name_or_path.size() > 5 && name_or_path.substr(name_or_path.size() - 5) == ".yaml");
    const std::filesystem::path path = is_path ? std::filesystem::path(name_or_path)
                                               : DataDir() / "synth" / (name_or_path + ".yaml");
    const std::string file = path.string();
    if (!is_path && !std::filesystem::exists(path)) {
        Fail("synth: unknown preset '", name_or_path, "' (no ", file,
             "); presets: tiny, standard, dense-traffic");
    }
    const YAML::Node root = yaml::LoadFile(file);
    if (!root.IsMap()) Fail(file, ": expected a mapping at the top level");
    SynthConfig c;
    c.name = path.stem().string();
    yaml::Fields top = yaml::Fields::Reader(root, {file, ""});
    top("name", c.name)("scans", c.scans)("default_reflectivity", c.default_reflectivity);
    for (const char* section :
         {"lidar", "street", "ego", "traffic", "scenery", "reflectivity", "camera", "albedo"})
        top.Declare(section);
    top.Close();
    LidarConfig& l = c.lidar;
    ReadSection(root["lidar"], file, "lidar",
                {{"beams", &l.beams},
                 {"azimuth_steps", &l.azimuth_steps},
                 {"elevation_max_deg", &l.elevation_max_deg},
                 {"elevation_min_deg", &l.elevation_min_deg},
                 {"height", &l.height},
                 {"max_range", &l.max_range},
                 {"min_range", &l.min_range},
                 {"range_noise", &l.range_noise},
                 {"dropout", &l.dropout},
                 {"far_dropout", &l.far_dropout},
                 {"outlier_rate", &l.outlier_rate},
                 {"rate_hz", &l.rate_hz}});
    StreetConfig& s = c.street;
    ReadSection(root["street"], file, "street",
                {{"layout", &s.layout},
                 {"straight_before", &s.straight_before},
                 {"turn_radius", &s.turn_radius},
                 {"turn_angle_deg", &s.turn_angle_deg},
                 {"margin", &s.margin}});
    EgoConfig& e = c.ego;
    ReadSection(root["ego"], file, "ego",
                {{"start_s", &e.start_s},
                 {"speed", &e.speed},
                 {"speed_wobble", &e.speed_wobble},
                 {"wobble_period", &e.wobble_period},
                 {"pitch_deg", &e.pitch_deg},
                 {"roll_deg", &e.roll_deg}});
    TrafficConfig& t = c.traffic;
    ReadSection(root["traffic"], file, "traffic",
                {{"same_speed_cars", &t.same_speed_cars},
                 {"overtaking_cars", &t.overtaking_cars},
                 {"oncoming_cars", &t.oncoming_cars},
                 {"starting_cars", &t.starting_cars},
                 {"trucks", &t.trucks},
                 {"buses", &t.buses},
                 {"other_vehicles", &t.other_vehicles},
                 {"persons", &t.persons},
                 {"bicyclists", &t.bicyclists}});
    SceneryConfig& g = c.scenery;
    ReadSection(root["scenery"], file, "scenery",
                {{"parked_car_spacing", &g.parked_car_spacing},
                 {"parked_car_prob", &g.parked_car_prob},
                 {"tree_spacing", &g.tree_spacing},
                 {"pole_spacing", &g.pole_spacing},
                 {"sign_prob", &g.sign_prob},
                 {"building_gap_prob", &g.building_gap_prob},
                 {"other_object_spacing", &g.other_object_spacing},
                 {"hedge_prob", &g.hedge_prob},
                 {"house_prob", &g.house_prob},
                 {"shrub_prob", &g.shrub_prob},
                 {"garden_tree_prob", &g.garden_tree_prob},
                 {"unlabeled_prob", &g.unlabeled_prob}});
    ReadClassMap(
        root["reflectivity"], file, "reflectivity",
        [&](std::uint16_t raw, const YAML::Node& v) { c.reflectivity[raw] = v.as<double>(); });
    CameraConfig& cam = c.camera;
    ReadSection(root["camera"], file, "camera",
                {{"enabled", &cam.enabled},
                 {"width", &cam.width},
                 {"height", &cam.height},
                 {"focal", &cam.focal},
                 {"cx", &cam.cx},
                 {"cy", &cam.cy},
                 {"sun_azimuth_deg", &cam.sun_azimuth_deg},
                 {"sun_elevation_deg", &cam.sun_elevation_deg},
                 {"ambient", &cam.ambient},
                 {"texture", &cam.texture},
                 {"max_range", &cam.max_range}});
    ReadClassMap(root["albedo"], file, "albedo", [&](std::uint16_t raw, const YAML::Node& v) {
        const auto rgb = v.as<std::vector<int>>();
        if (rgb.size() != 3 ||
            std::any_of(rgb.begin(), rgb.end(), [](int x) { return x < 0 || x > 255; }))
            Fail(file, ": albedo: expected [r, g, b] in 0..255, got '", YAML::Dump(v), "'");
        cam.albedo[raw] = {rgb[0], rgb[1], rgb[2]};
    });
    c.Validate();
    return c;
}

}  // namespace occ::synth

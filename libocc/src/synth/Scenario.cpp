#include "occ/synth/Scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "occ/core/Error.hpp"
#include "occ/core/Random.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/TextParse.hpp"

namespace occ::synth {

namespace {

// The ego path with margins on both sides, so that the world covers every scan's view.
Street MakeStreet(const SynthConfig& c, double duration) {
    const double s0 = EgoArclength(c.ego, 0.0);
    const double s1 = EgoArclength(c.ego, duration);
    return Street(c.street, std::min(s0, s1) - c.street.margin, std::max(s0, s1) + c.street.margin);
}

double Duration(const SynthConfig& c, int scans) { return scans / c.lidar.rate_hz; }

const SynthConfig& Validated(const SynthConfig& c, int scans) {
    c.Validate();
    if (scans <= 0) Fail("synth: the number of scans must be positive, got ", scans);
    return c;
}

}  // namespace

bool TruthBox::Contains(const Eigen::Vector3d& p, double margin) const {
    const Eigen::Vector3d q = box_to_sensor.inverse() * p;
    return (q.cwiseAbs() - half).maxCoeff() <= margin;
}

Scenario::Scenario(const SynthConfig& config, std::uint64_t seed, int num_scans)
    : config_(Validated(config, num_scans)),
      seed_(seed),
      num_scans_(num_scans),
      street_(MakeStreet(config, Duration(config, num_scans))),
      world_(config, seed, street_, Duration(config, num_scans)),
      lidar_(config, street_),
      camera_(config, street_) {
    // Times: the nominal period plus a sub-millisecond jitter, as the real sensor's clock.
    for (int i = 0; i < num_scans; ++i) {
        const double jitter =
            4e-4 * (UnitDouble(CounterHash(seed, 7, static_cast<std::uint64_t>(i))) - 0.5);
        times_.push_back(i == 0 ? 0.0 : i / config.lidar.rate_hz + jitter);
    }
    // A KITTI-like Tr: the axis permutation velodyne -> camera, slightly rotated, offset by a few
    // cm.
    Eigen::Matrix3d axes;
    axes << 0, -1, 0, 0, 0, -1, 1, 0, 0;
    const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(0.0042, Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(-0.0075, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(0.0061, Eigen::Vector3d::UnitZ()))
                                     .toRotationMatrix();
    tr_ = Eigen::Matrix4d::Identity();
    tr_.topLeftCorner<3, 3>() = axes * tilt;
    tr_.topRightCorner<3, 1>() = Eigen::Vector3d(-0.0119846, -0.0540398, -0.2921969);
    // KITTI's four cameras share the intrinsics; the 4th column is f times each one's offset
    // from cam0 (sequence 00's values at f = 718.856).
    const double f = config.camera.focal;
    const double cx = config.camera.cx;
    const double cy = config.camera.cy;
    const double baselines[4] = {0.0, -386.1448 / 718.856 * f, 45.38225 / 718.856 * f,
                                 -337.2877 / 718.856 * f};
    for (int k = 0; k < 4; ++k) {
        Matrix34f p = Matrix34f::Zero();
        p(0, 0) = static_cast<float>(f);
        p(0, 2) = static_cast<float>(cx);
        p(0, 3) = static_cast<float>(baselines[k]);
        p(1, 1) = static_cast<float>(f);
        p(1, 2) = static_cast<float>(cy);
        p(2, 2) = 1.0f;
        const std::string key = "P" + std::to_string(k);
        calib_.keys.push_back(key);
        calib_.matrices[key] = p;
    }
    calib_.keys.push_back("Tr");
    calib_.matrices["Tr"] = tr_.topRows<3>().cast<float>();
}

Eigen::Isometry3d Scenario::SensorToWorld(int i) const {
    const double t = Time(i);
    const double s = EgoArclength(config_.ego, t);
    const Eigen::Vector2d xy = street_.ToWorld(s, -1.75);
    const EgoConfig& e = config_.ego;
    const double pitch = e.pitch_deg * M_PI / 180.0 * std::sin(2.0 * M_PI * t / 7.0);
    const double roll = e.roll_deg * M_PI / 180.0 * std::sin(2.0 * M_PI * t / 5.0 + 1.0);
    return Eigen::Translation3d(xy.x(), xy.y(), config_.lidar.height) *
           Eigen::AngleAxisd(street_.Heading(s), Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

Eigen::Isometry3d Scenario::PoseInFirst(int i) const {
    return SensorToWorld(0).inverse() * SensorToWorld(i);
}

Eigen::Matrix4d Scenario::CameraPose(int i) const {
    // T = inv(Tr) * P * Tr  <=>  P = Tr * T * inv(Tr).
    return tr_ * PoseInFirst(i).matrix() * tr_.inverse();
}

SimulatedScan Scenario::Scan(int i, CastMode mode) const {
    return lidar_.Scan(world_.PrimitivesAt(Time(i)), SensorToWorld(i), seed_, i, mode);
}

camera::Pinhole Scenario::Camera() const {
    const Matrix34f& p2 = calib_.matrices.at("P2");
    // The matrices as calib.txt stores them (float32), so that a reader of the files projects
    // exactly as the renderer did.
    return camera::Pinhole(Eigen::Matrix<double, 3, 4>(p2.cast<double>()),
                           Eigen::Matrix4d(calib_.Tr().cast<double>()), config_.camera.width,
                           config_.camera.height);
}

CameraFrame Scenario::Photograph(int i) const {
    return camera_.Render(world_.PrimitivesAt(Time(i)), SensorToWorld(i), Camera(), seed_);
}

std::vector<TruthBox> Scenario::Truth(int i) const {
    std::vector<TruthBox> boxes;
    const Eigen::Isometry3d world_to_sensor = SensorToWorld(i).inverse();
    for (const Object& o : world_.Objects()) {
        const ObjectState st = world_.StateAt(o, Time(i));
        TruthBox b;
        b.scan = i;
        b.instance = o.instance;
        b.semantic = st.semantic;
        b.moving = st.moving;
        b.half = o.box_half;
        b.box_to_sensor = world_to_sensor * st.pose * Eigen::Translation3d(o.box_center);
        if (b.box_to_sensor.translation().head<2>().norm() > config_.lidar.max_range + 10.0)
            continue;
        boxes.push_back(b);
    }
    return boxes;
}

void WriteTruthBoxes(const std::filesystem::path& path, const std::vector<TruthBox>& boxes) {
    std::string text =
        "# OccNL synthetic truth: the box of every object near the sensor, per scan.\n"
        "# scan instance semantic moving hx hy hz  r00 r01 r02 tx  r10 r11 r12 ty  r20 r21 r22 tz\n"
        "# (h = half extents in metres; [R|t] maps the box frame to the scan's velodyne frame)\n";
    char buf[512];
    for (const TruthBox& b : boxes) {
        const Eigen::Matrix4d m = b.box_to_sensor.matrix();
        std::snprintf(buf, sizeof buf,
                      "%d %u %u %d %.6f %.6f %.6f  %.9f %.9f %.9f %.6f  %.9f %.9f %.9f %.6f  %.9f "
                      "%.9f %.9f %.6f\n",
                      b.scan, unsigned{b.instance}, unsigned{b.semantic}, b.moving ? 1 : 0,
                      b.half.x(), b.half.y(), b.half.z(), m(0, 0), m(0, 1), m(0, 2), m(0, 3),
                      m(1, 0), m(1, 1), m(1, 2), m(1, 3), m(2, 0), m(2, 1), m(2, 2), m(2, 3));
        text += buf;
    }
    io::WriteAtomic(path, text);
}

std::vector<TruthBox> ReadTruthBoxes(const std::filesystem::path& path) {
    const std::string what = io::ShortPath(path);
    const std::string text = io::ReadText(path);
    std::vector<TruthBox> boxes;
    for (const io::TextLine& line : io::SplitLines(text, what)) {
        if (line.text.front() == '#') continue;
        const std::vector<double> v = io::ParseDoubles(line.text, what, line.number);
        if (v.size() != 19)
            Fail(what, " line ", line.number, ": ", v.size(), " numbers, expected 19");
        TruthBox b;
        b.scan = static_cast<int>(v[0]);
        b.instance = static_cast<std::uint16_t>(v[1]);
        b.semantic = static_cast<std::uint16_t>(v[2]);
        b.moving = v[3] != 0.0;
        b.half = {v[4], v[5], v[6]};
        Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(7 + r * 4 + c)];
        }
        b.box_to_sensor = Eigen::Isometry3d(m);
        boxes.push_back(b);
    }
    return boxes;
}

SynthConfig WithPointsPerScan(SynthConfig config, std::uint64_t seed, int points) {
    const auto at_preset = static_cast<double>(Scenario(config, seed, 1).Scan(0).points.rows());
    if (at_preset <= 0) Fail("synth: the first scan of preset ", config.name, " has no points");
    const double steps = std::round(config.lidar.azimuth_steps * points / at_preset);
    config.lidar.azimuth_steps = static_cast<int>(std::clamp(steps, 16.0, 1.0e6));
    return config;
}

}  // namespace occ::synth

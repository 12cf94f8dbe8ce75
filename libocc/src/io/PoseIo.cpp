#include "occ/io/PoseIo.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/TextParse.hpp"

namespace occ {

Eigen::Matrix4f Calib::Tr() const {
    const auto it = matrices.find("Tr");
    if (it == matrices.end()) Fail("calib.txt: no Tr entry");
    return Homogeneous(it->second);
}

Eigen::Matrix4f Homogeneous(const Matrix34f& m) {
    Eigen::Matrix4f h = Eigen::Matrix4f::Identity();
    h.topRows<3>() = m;
    return h;
}

Eigen::Matrix4f VelodynePose(const Eigen::Matrix4f& P, const Eigen::Matrix4f& Tr) {
    // Official voxelizer (and semantic-kitti-api): T = inv(Tr) * P * Tr, float32 throughout,
    // evaluated left to right.
    const Eigen::Matrix4f tr_inv = Tr.inverse();
    const Eigen::Matrix4f left = tr_inv * P;
    return left * Tr;
}

}  // namespace occ

namespace occ::io {

const char* const kNoTrLine =
    "no 'Tr:' line (velodyne -> camera calibration). The calib.txt of KITTI's image archives "
    "(data_odometry_color / _gray) has none: use SemanticKITTI's calib.txt or that of "
    "data_odometry_calib.zip, which have it";

namespace {

Matrix34f ParseMatrix34(std::string_view text, const std::string& what, int line) {
    const std::vector<float> v = ParseFloats(text, what, line);
    if (v.size() != 12)
        Fail(what, " line ", line, ": ", v.size(), " numbers, expected 12 (3x4 row-major)");
    Matrix34f m;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
    }
    return m;
}

std::string FormatRow12(const double* v) {
    std::string line;
    char buf[40];
    for (int i = 0; i < 12; ++i) {
        std::snprintf(buf, sizeof buf, "%s%.12e", i == 0 ? "" : " ", v[i]);
        line += buf;
    }
    return line + "\n";
}

}  // namespace

void CheckRigid(const Eigen::Matrix3f& rotation, const std::string& what, int line) {
    const Eigen::Matrix3d r = rotation.cast<double>();
    const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    const double det = r.determinant();
    if (!(off <= kRigidTolerance) || !(std::abs(det - 1.0) <= kRigidTolerance)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "max |R^T R - I| = %.3g, det R = %.4g", off, det);
        Fail(what, " line ", line, ": the rotation is not orthonormal (", buf, ", tolerance ",
             kRigidTolerance, "); poses must be rigid transforms");
    }
}

std::vector<Eigen::Matrix4f> ReadPoses(const fs::path& path) {
    const std::string what = ShortPath(path, 2);
    std::vector<Eigen::Matrix4f> poses;
    const std::string text = ReadText(path);  // owns the lines' characters
    for (const TextLine& line : SplitLines(text, what)) {
        poses.push_back(Homogeneous(ParseMatrix34(line.text, what, line.number)));
        CheckRigid(poses.back().topLeftCorner<3, 3>(), what, line.number);
    }
    return poses;
}

void WritePoses(const fs::path& path, const std::vector<Eigen::Matrix4d>& poses) {
    std::string text;
    for (const Eigen::Matrix4d& p : poses) {
        double v[12];
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 4; ++c) v[r * 4 + c] = p(r, c);
        }
        text += FormatRow12(v);
    }
    WriteAtomic(path, text);
}

Calib ReadCalib(const fs::path& path) {
    const std::string what = ShortPath(path, 2);
    Calib calib;
    const std::string text = ReadText(path);  // owns the lines' characters
    for (const TextLine& line : SplitLines(text, what)) {
        const std::size_t colon = line.text.find(':');
        if (colon == std::string_view::npos || colon == 0) {
            Fail(what, " line ", line.number, ": expected 'KEY: 12 numbers'");
        }
        const std::string key(line.text.substr(0, colon));
        if (calib.matrices.count(key) != 0)
            Fail(what, " line ", line.number, ": duplicate key ", key);
        calib.matrices[key] = ParseMatrix34(line.text.substr(colon + 1), what, line.number);
        calib.keys.push_back(key);
    }
    if (calib.matrices.count("Tr") == 0) Fail(what, ": ", kNoTrLine);
    const Eigen::Matrix4f tr = calib.Tr();
    const int tr_line = 1 + static_cast<int>(std::find(calib.keys.begin(), calib.keys.end(), "Tr") -
                                             calib.keys.begin());
    CheckRigid(tr.topLeftCorner<3, 3>(), what, tr_line);
    return calib;
}

void WriteCalib(const fs::path& path, const Calib& calib) {
    std::string text;
    for (const std::string& key : calib.keys) {
        const Matrix34f& m = calib.matrices.at(key);
        double v[12];
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 4; ++c) v[r * 4 + c] = m(r, c);
        }
        text += key + ": " + FormatRow12(v);
    }
    WriteAtomic(path, text);
}

std::vector<double> ReadTimes(const fs::path& path) {
    const std::string what = ShortPath(path, 2);
    std::vector<double> times;
    const std::string text = ReadText(path);  // owns the lines' characters
    for (const TextLine& line : SplitLines(text, what)) {
        const std::vector<double> v = ParseDoubles(line.text, what, line.number);
        if (v.size() != 1)
            Fail(what, " line ", line.number, ": ", v.size(), " numbers, expected 1");
        if (v[0] < 0.0) Fail(what, " line ", line.number, ": negative time ", v[0]);
        if (!times.empty() && v[0] < times.back()) {
            Fail(what, " line ", line.number, ": time ", v[0], " is before the previous ",
                 times.back());
        }
        times.push_back(v[0]);
    }
    return times;
}

void WriteTimes(const fs::path& path, const std::vector<double>& times) {
    std::string text;
    char buf[40];
    for (double t : times) {
        std::snprintf(buf, sizeof buf, "%.6e\n", t);
        text += buf;
    }
    WriteAtomic(path, text);
}

}  // namespace occ::io

#include "CameraData.hpp"

#include "occ/core/Error.hpp"
#include "occ/core/Random.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/Png.hpp"

namespace occ::train {

namespace fs = std::filesystem;

namespace {

torch::Tensor Matrix(const double* data, std::vector<std::int64_t> shape) {
    return torch::from_blob(const_cast<double*>(data), shape, torch::kFloat64).clone();
}

// Eigen is column-major: copy into a row-major buffer first.
template <typename M>
torch::Tensor FromEigen(const M& m) {
    std::vector<double> rows(static_cast<std::size_t>(m.rows() * m.cols()));
    for (Eigen::Index r = 0; r < m.rows(); ++r)
        for (Eigen::Index c = 0; c < m.cols(); ++c)
            rows[static_cast<std::size_t>(r * m.cols() + c)] = static_cast<double>(m(r, c));
    if (m.cols() == 1) return Matrix(rows.data(), {m.rows()});
    return Matrix(rows.data(), {m.rows(), m.cols()});
}

}  // namespace

torch::Tensor NormaliseImage(const io::RgbImage& img, const CameraDataConfig& c) {
    torch::Tensor t = torch::empty({3, img.height, img.width}, torch::kFloat);
    float* out = t.data_ptr<float>();
    const std::size_t plane =
        static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
    for (std::size_t ch = 0; ch < 3; ++ch) {
        const auto scale = static_cast<float>(1.0 / c.std[ch]);
        const auto shift = static_cast<float>(c.mean[ch]);
        for (std::size_t p = 0; p < plane; ++p)
            out[ch * plane + p] = (static_cast<float>(img.rgb[3 * p + ch]) - shift) * scale;
    }
    return t;
}

CameraFrameSource::CameraFrameSource(std::shared_ptr<const pack::Pack> pack, std::string variant,
                                     const std::vector<std::string>& sequences,
                                     const fs::path& kitti_root, CameraDataConfig config,
                                     int max_frames)
    : pack_(std::move(pack)), variant_(std::move(variant)), config_(config) {
    const pack::VariantEntry& v = pack_->GetManifest().Variant(variant_);
    for (const std::string& s : sequences) {
        const auto it = v.frames.find(s);
        if (it == v.frames.end() || it->second.empty())
            Fail("pack ", pack_->GetManifest().pack_id, ": variant ", variant_,
                 " has no frames of sequence ", s);
        const io::KittiSequence seq = io::KittiSequence::Open(kitti_root / "sequences" / s);
        seq.P2();  // throws naming calib.txt
        if (!seq.HasImages())
            Fail(io::ShortPath(seq.Dir() / "image_2"),
                 ": missing (the camera model reads each frame's image; SemanticKITTI ships them "
                 "as data_odometry_color)");
        for (const pack::FrameEntry& e : it->second) {
            std::error_code ec;
            if (!fs::is_regular_file(seq.ImagePath(e.frame), ec))
                Fail(io::ShortPath(seq.ImagePath(e.frame)), ": missing (frame ", e.frame,
                     " of variant ", variant_, ")");
            frames_.emplace_back(s, e.frame);
        }
        sequences_.emplace(s, seq);
    }
    if (max_frames > 0 && frames_.size() > static_cast<std::size_t>(max_frames))
        frames_.resize(static_cast<std::size_t>(max_frames));
}

CameraSample CameraFrameSource::Load(std::size_t i, bool train, std::uint64_t key) const {
    const auto& [name, frame] = frames_.at(i);
    const io::KittiSequence& seq = sequences_.at(name);
    const io::RgbImage photo = io::ReadRgbPng(seq.ImagePath(frame));
    const camera::Pinhole cam(seq.P2(), seq.GetCalib().Tr(), photo.width, photo.height);
    const camera::ImageAug aug =
        camera::SampleImageAug(config_.image, photo.width, photo.height, train, key);
    const camera::BdaAug bda = camera::SampleBda(pack_->Grid(), train && config_.bda_flip, key);
    const int w = config_.image.width;
    const int h = config_.image.height;
    CameraSample s;
    s.image = NormaliseImage(camera::WarpImage(photo, aug, w, h), config_);
    s.p2 = FromEigen(cam.P2());
    s.lidar2cam = FromEigen(cam.Tr());
    s.post_rot = FromEigen(aug.post_rot);
    s.post_tran = FromEigen(aug.post_tran);
    s.bda = FromEigen(bda.matrix);
    const std::vector<std::int16_t> depth =
        camera::DepthTargets(seq.LoadScan(frame), cam, aug, w, h, config_.depth);
    s.depth = torch::from_blob(const_cast<std::int16_t*>(depth.data()),
                               {h / config_.depth.patch, w / config_.depth.patch}, torch::kInt16)
                  .to(torch::kLong);
    const std::vector<std::uint8_t> labels =
        camera::FlipVoxels(pack_->ReadFrame(variant_, name, frame).labels, pack_->Grid(), bda);
    const auto& d = pack_->Grid().dims;
    s.labels = torch::from_blob(const_cast<std::uint8_t*>(labels.data()), {d[0], d[1], d[2]},
                                torch::kUInt8)
                   .to(torch::kLong);
    return s;
}

CameraBatch Collate(const std::vector<CameraSample>& samples) {
    if (samples.empty()) Fail("camera batch: no samples");
    const auto stack = [&](torch::Tensor CameraSample::*field) {
        std::vector<torch::Tensor> parts;
        parts.reserve(samples.size());
        for (const CameraSample& s : samples) parts.push_back(s.*field);
        return torch::stack(parts);
    };
    return {stack(&CameraSample::image),     stack(&CameraSample::p2),
            stack(&CameraSample::lidar2cam), stack(&CameraSample::post_rot),
            stack(&CameraSample::post_tran), stack(&CameraSample::bda),
            stack(&CameraSample::depth),     stack(&CameraSample::labels)};
}

std::uint64_t CameraKey(std::uint64_t seed, int epoch, std::size_t position) {
    return CounterHash(seed, static_cast<std::uint64_t>(epoch), position, 0x63616d);  // "cam"
}

}  // namespace occ::train

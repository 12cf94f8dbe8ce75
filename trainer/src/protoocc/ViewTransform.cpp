#include "protoocc/ViewTransform.hpp"

#include "occ/core/Error.hpp"

namespace occ::train {

torch::Tensor FrustumGeometry(const torch::Tensor& p2, const torch::Tensor& lidar2cam,
                              const torch::Tensor& post_rot, const torch::Tensor& post_tran,
                              const torch::Tensor& bda, int image_w, int image_h, int feat_w,
                              int feat_h, const camera::DepthBins& bins) {
    if (feat_w < 2 || feat_h < 2 || image_w < 2 || image_h < 2)
        Fail("FrustumGeometry: image ", image_w, " x ", image_h, " and features ", feat_w, " x ",
             feat_h, " must be at least 2 x 2");
    const auto f64 = torch::TensorOptions().dtype(torch::kDouble).device(p2.device());
    const std::int64_t depth_bins = bins.Bins();
    const torch::Tensor d = bins.d_min + bins.step * torch::arange(depth_bins, f64);
    const torch::Tensor u = torch::linspace(0.0, image_w - 1.0, feat_w, f64);
    const torch::Tensor v = torch::linspace(0.0, image_h - 1.0, feat_h, f64);
    const std::vector<torch::Tensor> m = torch::meshgrid({d, v, u}, "ij");  // [D, h, w] each
    const torch::Tensor frustum = torch::stack({m[2], m[1], m[0]}, -1);     // (u, v, d)
    const std::int64_t b = p2.size(0);
    const auto batch = [&](const torch::Tensor& t) {
        return t.to(torch::kDouble).reshape({b, 1, 1, 1, t.size(-2), t.size(-1)});
    };
    // Undo the image augmentation: q = inv(post_rot) (frustum - post_tran).
    torch::Tensor q = frustum.unsqueeze(0) - post_tran.to(torch::kDouble).reshape({b, 1, 1, 1, 3});
    q = torch::matmul(batch(post_rot).inverse(), q.unsqueeze(-1)).squeeze(-1);
    // (u d, v d, d) = P2 [X; 1]: X = inv(P2[:, :3]) ((u d, v d, d) - P2[:, 3]).
    const torch::Tensor depth = q.select(-1, 2).unsqueeze(-1);
    torch::Tensor c = torch::cat({q.narrow(-1, 0, 2) * depth, depth}, -1);
    const torch::Tensor p = p2.to(torch::kDouble);
    c = c - p.select(-1, 3).reshape({b, 1, 1, 1, 3});
    torch::Tensor x = torch::matmul(batch(p.narrow(-1, 0, 3)).inverse(), c.unsqueeze(-1));
    // velodyne = inv(Tr) [X; 1], then the BDA: one 4 x 4 matrix.
    const torch::Tensor to_grid =
        torch::matmul(bda.to(torch::kDouble), lidar2cam.to(torch::kDouble).inverse());
    const torch::Tensor rot = to_grid.narrow(-2, 0, 3).narrow(-1, 0, 3);
    const torch::Tensor tran = to_grid.narrow(-2, 0, 3).select(-1, 3);
    x = torch::matmul(batch(rot), x).squeeze(-1) + tran.reshape({b, 1, 1, 1, 3});
    return x;
}

torch::Tensor SplatToVoxels(const torch::Tensor& depth, const torch::Tensor& context,
                            const torch::Tensor& geometry, const GridSpec& grid,
                            VoxelIndexRule rule) {
    const std::int64_t b = depth.size(0), n_depth = depth.size(1), h = depth.size(2),
                       w = depth.size(3), channels = context.size(1);
    if (context.size(0) != b || context.size(2) != h || context.size(3) != w ||
        geometry.sizes() != torch::IntArrayRef({b, n_depth, h, w, 3}))
        Fail("SplatToVoxels: depth ", depth.sizes(), ", context ", context.sizes(),
             " and geometry ", geometry.sizes(), " do not fit together");
    const auto f64 = torch::TensorOptions().dtype(torch::kDouble).device(geometry.device());
    const torch::Tensor origin = torch::tensor(
        {double{grid.origin.x()}, double{grid.origin.y()}, double{grid.origin.z()}}, f64);
    const torch::Tensor scaled = (geometry.to(torch::kDouble) - origin) / double{grid.voxel_size};
    const torch::Tensor cell =
        (rule == VoxelIndexRule::kTruncate ? torch::trunc(scaled) : torch::floor(scaled))
            .to(torch::kLong);
    const torch::Tensor dims = torch::tensor(
        {std::int64_t{grid.dims[0]}, std::int64_t{grid.dims[1]}, std::int64_t{grid.dims[2]}},
        torch::TensorOptions().dtype(torch::kLong).device(geometry.device()));
    const torch::Tensor inside = ((cell >= 0) & (cell < dims)).all(-1).reshape(-1);
    const torch::Tensor sample = torch::arange(b, cell.options()).reshape({b, 1, 1, 1});
    const torch::Tensor flat =
        (((sample * grid.dims[0] + cell.select(-1, 0)) * grid.dims[1] + cell.select(-1, 1)) *
             grid.dims[2] +
         cell.select(-1, 2))
            .reshape(-1);
    // Each point's features: its depth probability times its pixel's context, [B, D, h, w, C].
    const torch::Tensor feats =
        (depth.unsqueeze(-1) * context.permute({0, 2, 3, 1}).unsqueeze(1)).reshape({-1, channels});
    const torch::Tensor keep = inside.nonzero().squeeze(1);
    torch::Tensor out = torch::zeros({b * grid.NumVoxels(), channels}, context.options());
    out = out.index_add(0, flat.index_select(0, keep), feats.index_select(0, keep));
    return out.view({b, grid.dims[0], grid.dims[1], grid.dims[2], channels})
        .permute({0, 4, 1, 2, 3})
        .contiguous();
}

}  // namespace occ::train

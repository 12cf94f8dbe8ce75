"""The whole ProtoOcc network and its L_base in python3-torch, composed of the block restatements
beside this file (each checked against its LibTorch block by the trainer's tests) plus the parts
that have no block test of their own here: a ResNet with a stem width, the frustum geometry and
splat, the noisy class masks and the sampled query loss. Written from shared/spec/protoocc.md
and trainer/src/protoocc/*.hpp, as the C++ model composes them (ProtoOccModel.cpp). Used by
benchmark/perf/protoocc_step.py to time the same network's training step in PyTorch.

The sizes come from a dict (ProtoOccNet(cfg)); see CONFIG_KEYS. As a script it is the oracle of
the whole model's eval-mode forward (ProtoOccTest): argv WEIGHTS_OUT ORACLE_OUT, TINY's sizes,
float64, batch-norm statistics randomised; saves the inputs, the voxel head's logits, the depth
probabilities, the semantic scores at the training grid and the gradients of mean(scores^2)
for a few parameters."""
import os
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F
from scipy.optimize import linear_sum_assignment

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import depth_net_oracle as dn  # noqa: E402
import dual_branch_oracle as db  # noqa: E402
import query_decoder_oracle as qd  # noqa: E402
import voxel_head_oracle as vh  # noqa: E402

CONFIG_KEYS = ("backbone", "stem", "neck", "context", "voxel", "proto", "blocks", "groups",
               "points", "width", "height", "d_min", "d_step", "bins", "origin", "splat_voxel",
               "splat_dims", "grid_dims")
DEPTHS = {"resnet18": ((2, 2, 2, 2), False), "resnet34": ((3, 4, 6, 3), False),
          "resnet50": ((3, 4, 6, 3), True), "resnet101": ((3, 4, 23, 3), True)}
CLASSES, HEADS = 20, 8
# Sequence 00's P2 and Tr (calib.txt), for the inputs of the oracle and of the step benchmark.
KITTI_P2 = [718.856, 0.0, 607.1928, 45.38225, 0.0, 718.856, 185.2157, -0.1130887, 0.0, 0.0, 1.0,
            0.003779761]
KITTI_TR = [4.276802385584e-04, -9.999672484946e-01, -8.084491683471e-03, -1.198459927713e-02,
            -7.210626507497e-03, 8.081198471645e-03, -9.999413164504e-01, -5.403984729748e-02,
            9.999738645903e-01, 4.859485810390e-04, -7.206933692422e-03, -2.921968648686e-01]
# SemanticKITTI's class frequencies (the released class_frequencies), for the query tables.
FREQ = [5.41773033e09, 1.57835390e07, 1.25136000e05, 1.18809000e05, 6.46799000e05,
        8.21951000e05, 2.62978000e05, 2.83696000e05, 2.04750000e05, 6.16887030e07,
        4.50296100e06, 4.48836500e07, 2.26992300e06, 5.68402180e07, 1.57196520e07,
        1.58442623e08, 2.06162300e06, 3.69705220e07, 1.15198800e06, 3.34146000e05]


class Block(nn.Module):
    """torchvision's BasicBlock / Bottleneck, names included."""

    def __init__(self, cin, planes, stride, bottleneck):
        super().__init__()
        out = planes * 4 if bottleneck else planes
        self.bottleneck = bottleneck
        if bottleneck:
            self.conv1 = nn.Conv2d(cin, planes, 1, bias=False)
            self.conv2 = nn.Conv2d(planes, planes, 3, stride, 1, bias=False)
            self.conv3 = nn.Conv2d(planes, out, 1, bias=False)
            self.bn3 = nn.BatchNorm2d(out)
        else:
            self.conv1 = nn.Conv2d(cin, planes, 3, stride, 1, bias=False)
            self.conv2 = nn.Conv2d(planes, planes, 3, 1, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(planes)
        self.bn2 = nn.BatchNorm2d(planes)
        self.downsample = None
        if stride != 1 or cin != out:
            self.downsample = nn.Sequential(nn.Conv2d(cin, out, 1, stride, bias=False),
                                            nn.BatchNorm2d(out))

    def forward(self, x):
        y = self.bn2(self.conv2(F.relu(self.bn1(self.conv1(x)))))
        if self.bottleneck:
            y = self.bn3(self.conv3(F.relu(y)))
        return F.relu(y + (self.downsample(x) if self.downsample is not None else x))


class ResNet(nn.Module):
    def __init__(self, depth, width):
        super().__init__()
        blocks, bottleneck = DEPTHS[depth]
        self.conv1 = nn.Conv2d(3, width, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(width)
        cin, self.channels = width, []
        for s in range(4):
            planes, layer = width << s, []
            for b in range(blocks[s]):
                layer.append(Block(cin, planes, 2 if b == 0 and s > 0 else 1, bottleneck))
                cin = planes * 4 if bottleneck else planes
            setattr(self, f"layer{s + 1}", nn.Sequential(*layer))
            self.channels.append(cin)

    def forward(self, x):
        x = F.max_pool2d(F.relu(self.bn1(self.conv1(x))), 3, 2, 1)
        out = []
        for s in range(4):
            x = getattr(self, f"layer{s + 1}")(x)
            out.append(x)
        return out


class Neck(nn.Module):
    def __init__(self, c4, c5, out):
        super().__init__()
        self.lateral4, self.lateral5 = nn.Conv2d(c4, out, 1), nn.Conv2d(c5, out, 1)
        self.fpn4 = nn.Conv2d(out, out, 3, padding=1)

    def forward(self, c4, c5):
        return self.fpn4(self.lateral4(c4) + F.interpolate(self.lateral5(c5), scale_factor=2,
                                                           mode="nearest"))


class VoxelHead(nn.Module):
    def __init__(self, cin, feats, classes):
        super().__init__()
        self.conv = nn.Conv3d(cin, feats, 3, padding=1)
        self.hidden = nn.Linear(feats, 2 * feats)
        self.classifier = nn.Linear(2 * feats, classes)

    def forward(self, x):
        f = F.relu(self.conv(x))
        logits = self.classifier(F.softplus(self.hidden(f.permute(0, 2, 3, 4, 1))))
        return logits.permute(0, 4, 1, 2, 3).contiguous(), f


def set_block_sizes(cfg):
    """The block restatements read their sizes from module constants; set them to cfg's."""
    dn.IN, dn.MID, dn.CTX, dn.D, dn.CAM = cfg["neck"], cfg["neck"], cfg["context"], cfg["bins"], 33
    db.IN, db.OUT, db.Z = cfg["context"], cfg["voxel"], cfg["splat_dims"][2]
    db.BLOCKS = cfg["blocks"]
    db.F2, db.F3, db.F4 = db.OUT // 2, db.OUT * 4, db.OUT * 8
    db.B1, db.B2, db.B3 = 2 * db.IN, 4 * db.IN, 8 * db.IN
    qd.K, qd.C, qd.H, qd.P = CLASSES, cfg["voxel"], HEADS, cfg["proto"]


class ProtoOccNet(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        self.cfg = cfg
        set_block_sizes(cfg)
        self.img_backbone = ResNet(cfg["backbone"], cfg["stem"])
        ch = self.img_backbone.channels
        self.img_neck = Neck(ch[2], ch[3], cfg["neck"])
        self.depth_net = dn.build()
        self.img_bev_encoder_backbone = db.Encoder()
        self.cnn3d_decoder = VoxelHead(cfg["voxel"], cfg["proto"], CLASSES)
        self.prototype_query_decoder = qd.Decoder()

    def forward(self, image, p2, tr, post_rot, post_tran, bda):
        cfg = self.cfg
        stages = self.img_backbone(image)
        feats = self.img_neck(stages[2], stages[3])
        cam = dn.camera_numbers(p2, tr, post_rot, post_tran, bda).to(feats.dtype)
        out = dn.forward(self.depth_net, feats, cam)
        depth = torch.softmax(out[:, :cfg["bins"]], 1)
        context = out[:, cfg["bins"]:cfg["bins"] + cfg["context"]]
        geometry = frustum(cfg, p2, tr, post_rot, post_tran, bda, feats.shape[3], feats.shape[2])
        voxels = splat(depth, context, geometry, cfg)
        encoded = self.img_bev_encoder_backbone(voxels)
        logits, features = self.cnn3d_decoder(encoded)
        groups = cfg["groups"] if self.training else 0
        noisy = noisy_class_masks(logits.detach().argmax(1), groups) if groups else None
        cls, masks = self.prototype_query_decoder(encoded, logits, features, noisy, groups)
        pad = groups * CLASSES
        group = [slice(g * CLASSES, (g + 1) * CLASSES) for g in range(groups)]
        return {"logits": logits, "depth": depth, "query": (cls[:, pad:], masks[:, pad:]),
                "rpl": [(cls[:, s], masks[:, s]) for s in group]}


def frustum(cfg, p2, tr, post_rot, post_tran, bda, feat_w, feat_h):
    """FrustumGeometry: the feature pixels' rays at the depth bins, in the grid frame, float64."""
    f64 = dict(dtype=torch.float64)
    d = cfg["d_min"] + cfg["d_step"] * torch.arange(cfg["bins"], **f64)
    u = torch.linspace(0, cfg["width"] - 1, feat_w, **f64)
    v = torch.linspace(0, cfg["height"] - 1, feat_h, **f64)
    dd, vv, uu = torch.meshgrid(d, v, u, indexing="ij")
    q = torch.stack([uu, vv, dd], -1)[None] - post_tran.double()[:, None, None, None]
    b = p2.shape[0]
    q = (torch.linalg.inv(post_rot.double()).view(b, 1, 1, 1, 3, 3) @ q[..., None])[..., 0]
    c = torch.cat([q[..., :2] * q[..., 2:], q[..., 2:]], -1)
    c = c - p2.double()[:, None, None, None, :, 3]
    x = (torch.linalg.inv(p2.double()[..., :3]).view(b, 1, 1, 1, 3, 3) @ c[..., None])
    to_grid = bda.double() @ torch.linalg.inv(tr.double())
    rot, tran = to_grid[:, :3, :3], to_grid[:, :3, 3]
    return (rot.view(b, 1, 1, 1, 3, 3) @ x)[..., 0] + tran.view(b, 1, 1, 1, 3)


def splat(depth, context, geometry, cfg):
    """SplatToVoxels with the released truncation: sum of depth x context per voxel."""
    b, _, h, w = depth.shape
    dims = cfg["splat_dims"]
    origin = torch.tensor(cfg["origin"], dtype=torch.float64)
    cell = torch.trunc((geometry - origin) / cfg["splat_voxel"]).long()
    inside = ((cell >= 0) & (cell < torch.tensor(dims))).all(-1).reshape(-1)
    sample = torch.arange(b).view(b, 1, 1, 1)
    flat = (((sample * dims[0] + cell[..., 0]) * dims[1] + cell[..., 1]) * dims[2]
            + cell[..., 2]).reshape(-1)
    feats = (depth[..., None] * context.permute(0, 2, 3, 1)[:, None]).reshape(-1, context.shape[1])
    keep = inside.nonzero()[:, 0]
    out = torch.zeros(b * dims[0] * dims[1] * dims[2], context.shape[1], dtype=context.dtype)
    out = out.index_add(0, flat[keep], feats[keep])
    return out.view(b, *dims, -1).permute(0, 4, 1, 2, 3).contiguous()


def noisy_class_masks(labels, groups, mask_noise=0.2, scale_noise=0.1):
    """NoisyClassMasks: each class's argmax mask per group, XOR-flipped at mask_noise x area /
    volume, then with probability 0.5 rescaled as released."""
    b, dims = labels.shape[0], list(labels.shape[1:])
    volume = float(dims[0] * dims[1] * dims[2])
    cls = torch.arange(CLASSES).view(1, CLASSES, 1, 1, 1)
    flat = (labels[:, None] == cls).repeat(1, groups, 1, 1, 1).flatten(0, 1)
    ratio = flat.flatten(1).sum(1).double() * mask_noise / volume
    noised = flat ^ (torch.rand(flat.shape, dtype=torch.float64) < ratio.view(-1, 1, 1, 1))
    is_scale = torch.rand(flat.shape[0], dtype=torch.float64)
    s = (1 - torch.rand(flat.shape[0], dtype=torch.float64) * 2) * scale_noise
    out = []
    for m in range(flat.shape[0]):
        if float(is_scale[m]) <= 0.5:
            out.append(noised[m])
            continue
        size = [int(d * (1 + float(s[m]))) + 1 for d in dims]
        out.append(qd.scale_as_released(noised[m], size))
    return torch.stack(out).view(b, groups * CLASSES, *dims)


def query_tables(no_object=0.1, gamma=0.25):
    f = torch.tensor(FREQ, dtype=torch.float64)
    inv_log = 1 / f.log()
    cw = torch.cat([inv_log / inv_log[0], torch.tensor([no_object], dtype=torch.float64)])
    sw = ((1 / f) / (1 / f).min()) ** gamma
    return cw, sw


def sample_masks(masks, points, dims):
    """The masks' trilinear values at flat voxel indices (grid_sample, aligned corners)."""
    def norm(i, d):
        return i.double() / (d - 1) * 2 - 1 if d > 1 else torch.zeros_like(i, dtype=torch.float64)
    yz = dims[1] * dims[2]
    x, y, z = norm(points // yz, dims[0]), norm(points // dims[2] % dims[1], dims[1]), \
        norm(points % dims[2], dims[2])
    grid = torch.stack([z, y, x], -1).to(masks.dtype)
    grid = grid.view(points.shape[0], points.shape[1], 1, 1, 3)
    out = F.grid_sample(masks[:, None], grid, mode="bilinear", padding_mode="zeros",
                        align_corners=True)
    return out.view(points.shape[0], points.shape[1])


def scene_classes(target, sw):
    dims = list(target.shape[1:])
    scenes = []
    for b in range(target.shape[0]):
        t = target[b].reshape(-1)
        present = torch.unique(t)
        labels = present[present < CLASSES]
        w = torch.where(t < CLASSES, sw[t.clamp(max=CLASSES - 1)], torch.zeros(()).double())
        scenes.append((labels, (t[None] == labels[:, None]).float(), w))
    return scenes, dims


def group_loss(cls, masks, scenes, dims, cw, points, costs=(2.0, 5.0, 5.0),
               weights=(2.0, 5.0, 5.0)):
    """QueryGroupLoss: Hungarian matching on frequency-sampled points (scipy), class CE, and mask
    BCE and dice on importance-sampled points (oversample 3, importance 0.75)."""
    b_n, q_n, k1 = cls.shape
    labels = torch.full((b_n, q_n), k1 - 1, dtype=torch.long)
    rows = []  # (b, q, g)
    with torch.no_grad():
        for b, (present, tmasks, w) in enumerate(scenes):
            n = min(points, int((w > 0).sum()))
            idx = torch.multinomial(w[None], n, replacement=False)
            mp = sample_masks(masks[b].detach(), idx.expand(q_n, n), dims)
            tp = tmasks[:, idx[0]].to(mp.dtype)
            prob = torch.softmax(cls[b].detach(), -1)[:, present]
            bce = (F.softplus(-mp) @ tp.T + F.softplus(mp) @ (1 - tp).T) / n
            p = mp.sigmoid()
            dice = 1 - (2 * p @ tp.T + 1) / (p.sum(-1)[:, None] + tp.sum(-1)[None] + 1)
            cost = -costs[0] * prob + costs[1] * bce + costs[2] * dice
            qs, gs = linear_sum_assignment(cost.double().numpy())
            for q, g in zip(qs.tolist(), gs.tolist()):
                labels[b, q] = present[g]
                rows.append((b, q, g))
    cwd = cw.to(cls.dtype)
    wy = cwd[labels.reshape(-1)]
    per = F.cross_entropy(cls.reshape(-1, k1), labels.reshape(-1), reduction="none")
    loss_cls = weights[0] * (per * wy).sum() / wy.sum()
    rows.sort()
    sel = torch.tensor([b * q_n + q for b, q, _ in rows])
    pred_rows = masks.flatten(0, 1)[sel]
    targets = torch.stack([scenes[b][1][g] for b, _, g in rows])
    wts = torch.stack([scenes[b][2] for b, _, _ in rows])
    n = min(points, int((wts > 0).sum(1).min()))
    with torch.no_grad():
        labelled = int((wts > 0).sum(1).min())
        cand_n = min(labelled, int(n * 3.0))
        unc = min(cand_n, int(0.75 * n))
        cand = torch.multinomial(wts, cand_n, replacement=False)
        top = (-sample_masks(pred_rows.detach(), cand, dims).abs()).topk(unc, 1)[1]
        pts = cand.gather(1, top)
        if n > unc:
            rest = torch.multinomial((wts > 0).double(), n - unc, replacement=False)
            pts = torch.cat([pts, rest], 1)
    pred = sample_masks(pred_rows, pts, dims)
    tgt = targets.gather(1, pts)
    wr = cwd[torch.tensor([int(labels[b, q]) for b, q, _ in rows])]
    p = pred.sigmoid()
    dice = 1 - (2 * (p * tgt).sum(1) + 1) / (p.sum(1) + tgt.sum(1) + 1)
    loss_dice = weights[2] * (wr * dice).sum() / wr.sum()
    loss_mask = weights[1] * F.binary_cross_entropy_with_logits(pred, tgt, reduction="sum") / (
        wr.sum() * n)
    return loss_cls + loss_mask + loss_dice


def base_loss(out, target, output, depth_bins, cfg, tables):
    """BaseLossOf with the plain CE: voxel CE x10, Lovasz x10, geo and sem scal as released, the
    query set losses of every group, depth BCE x1."""
    logits = out["logits"]
    loss = 10.0 * F.cross_entropy(logits, target, ignore_index=255)
    loss = loss + 10.0 * vh.lovasz(torch.softmax(logits, 1), target)
    loss = loss + vh.geo_scal(logits, target) + vh.sem_scal(logits, target)
    cw, sw = tables
    scenes, dims = scene_classes(output, sw)
    for cls, masks in [out["query"]] + out["rpl"]:
        loss = loss + group_loss(cls, masks, scenes, dims, cw, cfg["points"])
    probs = out["depth"]
    d = probs.shape[1]
    t = depth_bins.reshape(-1)
    fg = t >= 0
    flat = probs.permute(0, 2, 3, 1).reshape(-1, d)[fg]
    onehot = F.one_hot(t[fg], d).to(flat.dtype)
    return loss + F.binary_cross_entropy(flat, onehot, reduction="sum") / max(1, int(fg.sum()))


def parameter_names(model):
    return sorted(f"{k} {'x'.join(map(str, v.shape))}" for k, v in model.named_parameters())


TINY = {"backbone": "resnet18", "stem": 8, "neck": 16, "context": 6, "voxel": 16, "proto": 6,
        "blocks": 1, "groups": 2, "points": 64, "width": 64, "height": 32, "d_min": 2.0,
        "d_step": 0.5, "bins": 112, "origin": [0.0, -25.6, -2.0], "splat_voxel": 6.4,
        "splat_dims": [8, 8, 4], "grid_dims": [16, 16, 8]}
CONV_GAIN, CLASSIFIER_GAIN = 50.0, 1.0
GRADIENTS = ("img_backbone.layer3.0.conv1.weight", "depth_net.context_conv.weight",
             "img_bev_encoder_backbone.vox_branch1.0.weight", "cnn3d_decoder.conv.weight",
             "prototype_query_decoder.cls_embed.weight")


def semantic_scores(cls, masks, dims):
    up = F.interpolate(masks, size=dims, mode="trilinear", align_corners=True)
    return torch.einsum("bqc,bqxyz->bcxyz", torch.softmax(cls, -1)[..., :-1], up.sigmoid())


def main(weights_out, oracle_out):
    torch.manual_seed(23)
    net = ProtoOccNet(TINY).double()
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, (nn.BatchNorm1d, nn.BatchNorm2d, nn.BatchNorm3d)):
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 1.5)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
            if isinstance(m, db.Grn):
                m.gamma.uniform_(-0.5, 0.5)
                m.beta.uniform_(-0.5, 0.5)
        net.prototype_query_decoder.prototype_EMA_feat.weight.uniform_(-1, 1)
        # Voxel features and logits wide enough that the prototypes' confidence gate passes
        # some voxels of several classes and stops others.
        net.cnn3d_decoder.conv.weight.mul_(CONV_GAIN)
        net.cnn3d_decoder.classifier.weight.mul_(CLASSIFIER_GAIN)
    torch.save({k: v.detach().clone() for k, v in net.state_dict().items()}, weights_out)
    b = 2
    p2 = torch.tensor(KITTI_P2, dtype=torch.float64).view(3, 4).repeat(b, 1, 1)
    p2[:, :2] *= TINY["width"] / 1241.0
    tr = torch.eye(4, dtype=torch.float64).repeat(b, 1, 1)
    tr[:, :3, :3] = torch.tensor([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]],
                                 dtype=torch.float64)
    tr[1, :3, 3] = torch.tensor([0.1, -0.2, 0.3], dtype=torch.float64)
    post_rot = torch.eye(3, dtype=torch.float64).repeat(b, 1, 1)
    post_rot[1, :2, :2] *= 0.9
    post_tran = torch.zeros(b, 3, dtype=torch.float64)
    post_tran[1, :2] = torch.tensor([-3.0, 2.0], dtype=torch.float64)
    bda = torch.eye(4, dtype=torch.float64).repeat(b, 1, 1)
    bda[1, 1, 1] = -1.0  # a y flip
    image = torch.randn(b, 3, TINY["height"], TINY["width"], dtype=torch.float64)
    net.eval()
    out = net(image, p2, tr, post_rot, post_tran, bda)
    scores = semantic_scores(*out["query"], TINY["grid_dims"])
    (scores ** 2).mean().backward()
    params = dict(net.named_parameters())
    oracle = {"image": image, "p2": p2, "tr": tr, "post_rot": post_rot, "post_tran": post_tran,
              "bda": bda, "logits": out["logits"].detach(), "depth": out["depth"].detach(),
              "scores": scores.detach()}
    for name in GRADIENTS:
        oracle["grad." + name] = params[name].grad.detach()
    torch.save(oracle, oracle_out)


if __name__ == "__main__":
    main(*sys.argv[1:3])

"""A restatement of ProtoOcc's prototype query decoder (trainer/src/protoocc/QueryDecoder.hpp),
from shared/spec/protoocc.md and the header, float64: query = MLP(learnable + MLP(agnostic bank)
+ MLP(adaptive prototypes)); LN(q + MHA(q, q, q)); post LN; class logits (+ no object) and mask
logits einsum(MLP(q), voxels); semantic scores from trilinear-upsampled masks. 5 classes, 16
channels, 4 heads, 6-d head features, grid 4 x 4 x 2. A training step (dropout 0) first moves the
bank. Robust prototype learning: 2 noisy groups whose prototypes are the batch means over given
noisy masks, placed before the matching queries, with the attention mask (matching queries see
only themselves, a group itself and the matching queries); and the released mask rescaling (a
nearest resize to a cube of the first size, moved by trunc((dims - size) / 2), clamped).
argv: WEIGHTS_OUT ORACLE_OUT."""
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

K, C, H, P = 5, 16, 4, 6


def mlp(i, w):
    return nn.Sequential(nn.Linear(i, w), nn.ReLU(), nn.Linear(w, w), nn.ReLU(), nn.Linear(w, w))


def adaptive(logits, feats):
    p = torch.softmax(logits, 1)
    top = p.topk(2, dim=1)[0]
    keep = ~((1.0 - (top[:, 0] - top[:, 1])) >= 0.9)
    label = p.argmax(1)
    f = feats.permute(0, 2, 3, 4, 1)
    rows = []
    for c in range(K):
        m = (label == c) & keep
        rows.append(f[m].mean(0) if m.any() else feats.new_zeros(P))
    return torch.stack(rows)


class Decoder(nn.Module):
    def __init__(self):
        super().__init__()
        self.post_norm = nn.LayerNorm(C)
        self.query_feat = nn.Embedding(K, C)
        self.prototype_EMA_feat = nn.Embedding(K, P)
        self.register_buffer("proto_first_flag", torch.ones(K, dtype=torch.bool))
        self.global_protoEMA_agg = mlp(P, C)
        self.local_protoEMA_agg = mlp(P, C)
        self.for_query_embed = mlp(C, C)
        layer = nn.Module()
        att = nn.Module()
        att.attn = nn.MultiheadAttention(C, H, dropout=0.0)
        layer.attentions = nn.ModuleList([att])
        layer.norms = nn.ModuleList([nn.LayerNorm(C)])
        self.query_self_attn = nn.Module()
        self.query_self_attn.decoder = nn.Module()
        self.query_self_attn.decoder.layers = nn.ModuleList([layer])
        self.cls_embed = nn.Linear(C, K + 1)
        self.mask_embed = mlp(C, C)

    def forward(self, voxels, logits, feats, noisy=None, groups=0):
        a = adaptive(logits.detach(), feats)
        local = a
        if groups:
            f = feats.permute(0, 2, 3, 4, 1)
            rows = []
            for i in range(groups * K):
                m = noisy[:, i]
                rows.append(f[m].mean(0) if m.any() else feats.new_zeros(P))
            local = torch.cat([torch.stack(rows), a])
        if self.training:
            with torch.no_grad():
                w = self.prototype_EMA_feat.weight
                for c in range(K):
                    if float(a[c].sum()) != 0:
                        if self.proto_first_flag[c]:
                            w[c] = a[c]
                            self.proto_first_flag[c] = False
                        w[c] = w[c] * 0.99 + a[c] * 0.01
        n = groups + 1
        q = self.query_feat.weight.repeat(n, 1) \
            + self.global_protoEMA_agg(self.prototype_EMA_feat.weight).repeat(n, 1) \
            + self.local_protoEMA_agg(local)
        q = self.for_query_embed(q).unsqueeze(1).repeat(1, voxels.shape[0], 1)
        layer = self.query_self_attn.decoder.layers[0]
        mask = None
        if groups:
            pad, total = groups * K, n * K
            mask = torch.zeros(total, total, dtype=torch.bool)
            mask[pad:, :pad] = True
            for g in range(groups):
                mask[g * K:(g + 1) * K, (g + 1) * K:pad] = True
                mask[g * K:(g + 1) * K, :g * K] = True
        q = layer.norms[0](q + layer.attentions[0].attn(q, q, q, attn_mask=mask)[0])
        out = self.post_norm(q).transpose(0, 1)
        return self.cls_embed(out), torch.einsum("bqc,bcxyz->bqxyz", self.mask_embed(out), voxels)


def main(weights_out, oracle_out):
    torch.manual_seed(41)
    dec = Decoder().double()
    torch.save({k: v.detach().clone() for k, v in dec.state_dict().items()}, weights_out)
    voxels = torch.randn(2, C, 4, 4, 2, dtype=torch.float64, requires_grad=True)
    logits = torch.randn(2, K, 4, 4, 2, dtype=torch.float64) * 3
    logits[:, 3] -= 40  # class 3 has no confident voxel: a zero prototype
    feats = torch.randn(2, P, 4, 4, 2, dtype=torch.float64)
    dec.eval()
    cls, masks = dec(voxels, logits, feats)
    (cls.sum() + (masks ** 2).sum()).backward()
    up = F.interpolate(masks.detach(), size=(8, 8, 4), mode="trilinear", align_corners=True)
    sem = torch.einsum("bqc,bqxyz->bcxyz", torch.softmax(cls.detach(), -1)[..., :-1], up.sigmoid())
    out = {"voxels": voxels.detach(), "logits": logits, "feats": feats, "cls": cls.detach(),
           "masks": masks.detach(), "semantic": sem, "grad.voxels": voxels.grad,
           "grad.bank": dec.prototype_EMA_feat.weight.grad}
    dec.train()
    cls_t, masks_t = dec(voxels.detach(), logits, feats)
    out.update({"train.cls": cls_t.detach(), "train.masks": masks_t.detach(),
                "train.bank": dec.prototype_EMA_feat.weight.detach().clone(),
                "train.first": dec.proto_first_flag.clone()})
    # Robust prototype learning on a fresh copy of the same weights.
    rpl = Decoder().double()
    rpl.load_state_dict(torch.load(weights_out))
    rpl.train()
    noisy = torch.rand(2, 2 * K, 4, 4, 2) < 0.3
    noisy[:, 4] = False  # an empty noisy mask: a zero prototype
    cls_r, masks_r = rpl(voxels.detach(), logits, feats, noisy, 2)
    out.update({"rpl.noisy": noisy, "rpl.cls": cls_r.detach(), "rpl.masks": masks_r.detach()})
    scale_in = torch.rand(8, 8, 4) < 0.4
    out["scale.in"] = scale_in
    for name, size in (("up", [9, 9, 5]), ("down", [7, 8, 3])):
        out["scale." + name] = scale_as_released(scale_in, size)
    torch.save(out, oracle_out)


def scale_as_released(mask, size):
    cube = F.interpolate(mask.double()[None, None], size[0], mode="nearest")[0, 0]
    at = torch.where(cube > 0.5)
    out = torch.zeros(mask.shape, dtype=torch.bool)
    dims = torch.tensor(mask.shape, dtype=torch.float64)
    shift = ((dims - torch.tensor(size, dtype=torch.float64)) * 0.5).long()  # toward zero
    idx = [(at[a] + shift[a]).clamp(0, mask.shape[a] - 1) for a in range(3)]
    out[idx[0], idx[1], idx[2]] = True
    return out


if __name__ == "__main__":
    main(*sys.argv[1:3])

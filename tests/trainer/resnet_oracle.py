"""The oracle of trainer/src/protoocc/ResNet.cpp: torchvision's own ResNet (python3-torchvision),
in float64, on the weights of scripts/export_resnet50.py --random with its batch-norm statistics
and affine parameters randomised (so that they matter).

argv: DEPTH WEIGHTS_OUT ORACLE_OUT. Writes the weights (a plain dict, fc.* included, which the
loader must skip) and a dict with the input, layer1..layer4 in eval mode, layer1..layer4 in train
mode, and the gradients of a few parameters of loss = sum_s mean(layer_s ** 2) in train mode."""
import sys

import torch
import torchvision


def main(depth, weights_out, oracle_out):
    torch.manual_seed(3)
    model = getattr(torchvision.models, depth)(weights=None).double()
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 1.5)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
    torch.save({k: v.detach().clone() for k, v in model.state_dict().items()}, weights_out)
    x = torch.randn(2, 3, 64, 96, dtype=torch.float64)

    def stages():
        y = model.maxpool(model.relu(model.bn1(model.conv1(x))))
        out = []
        for layer in (model.layer1, model.layer2, model.layer3, model.layer4):
            y = layer(y)
            out.append(y)
        return out

    oracle = {"input": x}
    model.eval()
    with torch.no_grad():
        for i, s in enumerate(stages()):
            oracle[f"eval.layer{i + 1}"] = s
    model.train()
    outs = stages()
    for i, s in enumerate(outs):
        oracle[f"train.layer{i + 1}"] = s.detach()
    loss = sum((s ** 2).mean() for s in outs)
    loss.backward()
    params = dict(model.named_parameters())
    for name in ("conv1.weight", "bn1.weight", "layer1.0.conv1.weight", "layer4.1.conv2.weight"):
        oracle["grad." + name] = params[name].grad.detach()
    torch.save(oracle, oracle_out)


if __name__ == "__main__":
    main(*sys.argv[1:4])

"""CenterPoseTrack network without deformable convolution (SPEC section 1,
paper Fig. 2): four input stems summed, a small ResNet-style encoder, an
upsampling decoder to stride 4 and eleven 3x3-conv + ReLU + 1x1-conv heads."""
import math

import torch
import torch.nn as nn
import torch.nn.functional as F

from .targets import input_width_height

# Head name -> channels for one category, in the order of SPEC section 1.
HEADS = {
    "hm": 1, "wh": 2, "hps": 16, "reg": 2, "hm_hp": 8, "hp_offset": 2, "scale": 3,
    "tracking": 2, "tracking_hp": 16, "hps_uncertainty": 16, "scale_uncertainty": 3,
}
HEATMAP_HEADS = ("hm", "hm_hp")
INPUT_NAMES = ("image", "pre_img", "pre_hm", "pre_hm_hp")
INPUT_CHANNELS = {"image": 3, "pre_img": 3, "pre_hm": 1, "pre_hm_hp": 8}
OUTPUT_STRIDE = 4
DEEPEST_STRIDE = 32  # the encoder's last stage: input sides must be multiples of it
HEATMAP_PRIOR_BIAS = -2.19  # sigmoid(-2.19) ~ 0.1 (SPEC section 6)

# Backbone presets: stem width, widths of the four stride-2 stages, blocks per
# stage, decoder width, head width. "small" is the shipped choice (README).
PRESETS = {
    "tiny": dict(stem=16, widths=(24, 48, 96, 160), blocks=(1, 1, 1, 1), decoder=32, head=16),
    "small": dict(stem=24, widths=(32, 64, 128, 192), blocks=(1, 1, 2, 1), decoder=48, head=24),
    "base": dict(stem=32, widths=(64, 128, 256, 512), blocks=(2, 2, 2, 2), decoder=64, head=64),
}
# Backbones with pretrained weights (model_movenet.py): MoveNet.SinglePose.Lightning's
# MobileNetV2 + pyramid, trained on real photographs (training/pretrained/README.md).
PRETRAINED_BACKBONES = ("movenet",)
BACKBONES = tuple(PRESETS) + PRETRAINED_BACKBONES


def build_network(backbone, num_categories=1, pretrained=True):
    """The CenterPoseTrack network with the named backbone (BACKBONES).
    pretrained: for a pretrained backbone, load its weights (False when a
    checkpoint is loaded next anyway); ignored for the presets."""
    if backbone in PRESETS:
        return CenterPoseTrackNet(backbone, num_categories=num_categories)
    if backbone == "movenet":
        from .model_movenet import MoveNetTrackNet  # imports this module
        return MoveNetTrackNet(num_categories=num_categories, pretrained=pretrained)
    raise ValueError(f"unknown backbone {backbone!r} (known: {', '.join(BACKBONES)})")


def conv_bn_relu(cin, cout, k=3, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, k, stride, k // 2, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class BasicBlock(nn.Module):
    """ResNet basic block (two 3x3 convs with a residual)."""

    def __init__(self, cin, cout, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.down = None
        if stride != 1 or cin != cout:
            self.down = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + (x if self.down is None else self.down(x)))


class Head(nn.Module):
    """3x3 conv + ReLU + 1x1 conv (SPEC section 6)."""

    def __init__(self, cin, mid, cout, bias_init=0.0):
        super().__init__()
        self.conv = nn.Conv2d(cin, mid, 3, 1, 1)
        self.out = nn.Conv2d(mid, cout, 1)
        self.bias_init = bias_init
        self._init_out()

    def _init_out(self):
        nn.init.constant_(self.out.bias, self.bias_init)
        if self.bias_init == 0.0:
            nn.init.normal_(self.out.weight, std=0.001)  # small start for regressions

    def reset(self):
        """Fresh weights, as at construction (a head whose ReLUs all died)."""
        self.conv.reset_parameters()
        self.out.reset_parameters()
        self._init_out()

    def forward(self, x):
        return self.out(F.relu(self.conv(x)))


class CenterPoseTrackNet(nn.Module):
    """forward(image, pre_img, pre_hm, pre_hm_hp) -> dict of raw head maps
    (hm / hm_hp are logits here; ExportWrapper applies the sigmoid)."""

    def __init__(self, preset="small", num_categories=1):
        super().__init__()
        cfg = PRESETS[preset] if isinstance(preset, str) else dict(preset)
        self.preset = preset
        self.config = cfg
        stem = cfg["stem"]
        # 1. One stem per input, summed at stride 2 (paper Fig. 2, CenterTrack style).
        self.stems = nn.ModuleDict({name: conv_bn_relu(c, stem, 3, 2) for name, c in INPUT_CHANNELS.items()})
        # 2. Encoder: four stride-2 stages (stride 4, 8, 16, 32).
        stages, cin = [], stem
        for width, n in zip(cfg["widths"], cfg["blocks"]):
            blocks = [BasicBlock(cin, width, 2)] + [BasicBlock(width, width, 1) for _ in range(n - 1)]
            stages.append(nn.Sequential(*blocks))
            cin = width
        self.stages = nn.ModuleList(stages)
        # 3. Decoder: nearest x2 upsampling + lateral 1x1 of the skip + 3x3 conv,
        # from stride 32 back to stride 4.
        d = cfg["decoder"]
        self.top = conv_bn_relu(cfg["widths"][3], d, 1)
        self.laterals = nn.ModuleList([conv_bn_relu(w, d, 1) for w in cfg["widths"][:3]])
        self.smooth = nn.ModuleList([conv_bn_relu(d, d, 3) for _ in range(3)])
        # 4. Heads.
        heads = dict(HEADS)
        heads["hm"] = num_categories
        self.head_channels = heads
        self.heads = nn.ModuleDict({
            name: Head(d, cfg["head"], c, HEATMAP_PRIOR_BIAS if name in HEATMAP_HEADS else 0.0)
            for name, c in heads.items()})

    def forward(self, image, pre_img, pre_hm, pre_hm_hp):
        y = self.features(image, pre_img, pre_hm, pre_hm_hp)
        return {name: head(y) for name, head in self.heads.items()}

    def features(self, image, pre_img, pre_hm, pre_hm_hp):
        """The decoder's stride-4 feature map that every head reads."""
        x = (self.stems["image"](image) + self.stems["pre_img"](pre_img)
             + self.stems["pre_hm"](pre_hm) + self.stems["pre_hm_hp"](pre_hm_hp))
        skips = []
        for stage in self.stages:
            x = stage(x)
            skips.append(x)
        y = self.top(skips[3])
        for i in (2, 1, 0):  # strides 16, 8, 4
            y = F.interpolate(y, scale_factor=2.0, mode="nearest")
            y = self.smooth[i](y + self.laterals[i](skips[i]))
        return y


class ExportWrapper(nn.Module):
    """The exported graph: sigmoid on hm / hm_hp (the C++ Heads convention), the
    outputs as a tuple in HEADS order.

    fuse_heads: the heads' 3x3 convs become one conv with their filters stacked,
    and their 1x1 convs one grouped 1x1 conv (one group per head, its outputs
    padded to the widest head), split by head. The same function (a unit test
    compares it with the unfused net), but one large convolution instead of
    eleven small ones: about half the network's time was spent in the eleven
    head convs in OpenCV DNN.
    Built from the weights at construction: make the wrapper after loading."""

    def __init__(self, net, fuse_heads=False):
        super().__init__()
        self.net = net
        self.names = list(net.head_channels.keys())
        self.fused = None
        if fuse_heads:
            self.fused, self.group_width = _fused_heads([net.heads[n] for n in self.names])

    def forward(self, image, pre_img, pre_hm, pre_hm_hp):
        if self.fused is None:
            out = self.net(image, pre_img, pre_hm, pre_hm_hp)
        else:
            z = self.fused(self.net.features(image, pre_img, pre_hm, pre_hm_hp))
            groups = torch.split(z, self.group_width, dim=1)
            out = {n: g[:, :self.net.head_channels[n]] for n, g in zip(self.names, groups)}
        return tuple(torch.sigmoid(out[n]) if n in HEATMAP_HEADS else out[n] for n in self.names)


def _fused_heads(heads):
    """3x3 conv (every head's filters stacked) + ReLU + grouped 1x1 conv; returns
    it and the output channels per group (head k's outputs lead group k)."""
    cin, mid = heads[0].conv.in_channels, heads[0].conv.out_channels
    assert all(h.conv.in_channels == cin and h.conv.out_channels == mid for h in heads), "heads differ in width"
    width = max(h.out.out_channels for h in heads)
    n = len(heads)
    conv = nn.Conv2d(cin, n * mid, 3, 1, 1)
    out = nn.Conv2d(n * mid, n * width, 1, groups=n)
    with torch.no_grad():
        conv.weight.copy_(torch.cat([h.conv.weight for h in heads]))
        conv.bias.copy_(torch.cat([h.conv.bias for h in heads]))
        out.weight.zero_()
        out.bias.zero_()
        for k, h in enumerate(heads):
            c = h.out.out_channels
            out.weight[k * width:k * width + c] = h.out.weight
            out.bias[k * width:k * width + c] = h.out.bias
    return nn.Sequential(conv, nn.ReLU(), out).eval(), width


def count_parameters(model):
    return sum(p.numel() for p in model.parameters())


def count_macs(model, input_size):
    """Multiply-accumulates of one forward pass at input_size x input_size,
    counted by hooks on every Conv2d / ConvTranspose2d (BN, ReLU, adds ignored)."""
    total = [0]

    def conv_hook(module, inputs, output):
        kernel = module.kernel_size[0] * module.kernel_size[1] * module.in_channels // module.groups
        if isinstance(module, nn.ConvTranspose2d):  # each input value hits k*k*cout/groups outputs
            total[0] += inputs[0].numel() * module.kernel_size[0] * module.kernel_size[1] * module.out_channels // module.groups
        else:
            total[0] += output.numel() * kernel

    handles = [m.register_forward_hook(conv_hook) for m in model.modules()
               if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d))]
    was_training = model.training
    model.eval()
    with torch.no_grad():
        model(*example_inputs(input_size))
    model.train(was_training)
    for h in handles:
        h.remove()
    return total[0]


def example_inputs(input_size, batch=1, generator=None):
    """Random inputs with the network's shapes (image-like values ~N(0,1), priors in 0..1);
    input_size: a square side or (width, height)."""
    w, h = input_width_height(input_size)
    return (torch.randn(batch, 3, h, w, generator=generator), torch.randn(batch, 3, h, w, generator=generator),
            torch.rand(batch, 1, h, w, generator=generator), torch.rand(batch, 8, h, w, generator=generator))


def output_size(input_size):
    return int(math.floor(input_size / OUTPUT_STRIDE))

"""The CenterPoseTrack network on the pretrained MoveNet.SinglePose.Lightning
encoder and pyramid neck (movenet.py): backbone `movenet` of train.py.

- Inputs as for every backbone of this package (model.INPUT_NAMES, SPEC
  section 1): `image` and `pre_img` BGR, (pixel / 255 - mean) / std;
  `pre_hm`, `pre_hm_hp` in 0..1. A fixed 1x1 convolution (buffers, not
  trained) turns each image into what MoveNet was trained on (RGB,
  pixel * 2/255 - 1), so the C++ preprocessing and the model description stay
  as they are. It is a separate layer rather than folded into the stem
  because the stem's zero padding must be zero in MoveNet's units (a black
  pixel is -1 there, 0 is mid-grey), or the border pixels change.
- The four inputs are concatenated (3 + 3 + 1 + 8 channels) into MoveNet's
  stem convolution, whose weights for the 12 new channels start at zero: at
  initialisation the features are exactly the pretrained network's, whatever
  the previous frame and the priors (test_model_movenet.py checks it).
- The SPEC heads (model.Head: 3x3 conv + ReLU + 1x1) read the neck's stride-4
  map (24 channels); MoveNet's own person heads are dropped."""
import torch
import torch.nn as nn
import torch.nn.functional as F

from . import model as M
from . import movenet as MN
from .data import MEAN_BGR, STD_BGR

STEM_INPUTS = ("image", "pre_img", "pre_hm", "pre_hm_hp")  # concatenation order at the stem
CONFIG = dict(features=MN.FEATURE_CHANNELS, head=24)


def bgr_normalised_to_movenet(input_mean, input_scale, input_offset):
    """(3 x 3 x 1 x 1 weight, 3 bias) of the 1x1 conv mapping this package's
    normalised BGR to MoveNet's normalised RGB: with pixel_c = 255 (n_c std_c + mean_c),
    movenet_rgb[k] = (pixel_bgr[2 - k] - input_mean[k]) * input_scale[k] - input_offset."""
    weight = torch.zeros(3, 3, 1, 1)
    bias = torch.zeros(3)
    for k in range(3):
        c = 2 - k  # RGB channel k is BGR channel 2 - k
        weight[k, c, 0, 0] = input_scale[k] * 255.0 * float(STD_BGR[c])
        bias[k] = input_scale[k] * (255.0 * float(MEAN_BGR[c]) - input_mean[k]) - input_offset[0]
    return weight, bias


class MoveNetTrackNet(nn.Module):
    """forward(image, pre_img, pre_hm, pre_hm_hp) -> dict of raw head maps, as
    model.CenterPoseTrackNet (hm / hm_hp logits; export.ExportWrapper adds the sigmoid).
    pretrained: load the converted MoveNet weights (False: random, e.g. before a checkpoint is loaded)."""

    def __init__(self, num_categories=1, pretrained=True, weights_path=None, head_width=CONFIG["head"]):
        super().__init__()
        self.preset = "movenet"
        self.onnx_opset = MN.ONNX_OPSET  # export.py's default for this network (movenet.py says why)
        self.config = dict(CONFIG, head=head_width)
        base = MN.load_movenet(weights_path, with_heads=False) if pretrained else MN.MoveNetLightning(with_heads=False)
        weight, bias = bgr_normalised_to_movenet(base.input_mean, base.input_scale, base.input_offset)
        self.register_buffer("adapter_weight", weight)
        self.register_buffer("adapter_bias", bias)
        self.encoder, self.neck = base.encoder, base.neck
        self._widen_stem()
        heads = dict(M.HEADS)
        heads["hm"] = num_categories
        self.head_channels = heads
        self.heads = nn.ModuleDict({
            name: M.Head(MN.FEATURE_CHANNELS, head_width, c,
                         M.HEATMAP_PRIOR_BIAS if name in M.HEATMAP_HEADS else 0.0)
            for name, c in heads.items()})

    def _widen_stem(self):
        """MoveNet's 3-channel stem -> one taking all inputs; new channels' weights zero."""
        old = self.encoder.stem
        cin = sum(M.INPUT_CHANNELS[n] for n in STEM_INPUTS)
        new = MN.TFConv(cin, old.conv.out_channels, old.kernel, old.stride, act=old.act, tf_name=old.tf_name)
        with torch.no_grad():
            new.conv.weight.zero_()
            new.conv.weight[:, :3] = old.conv.weight  # "image" leads STEM_INPUTS
            new.conv.bias.copy_(old.conv.bias)
        self.encoder.stem = new

    def adapt(self, image_bgr_normalised):
        return F.conv2d(image_bgr_normalised, self.adapter_weight, self.adapter_bias)

    def features(self, image, pre_img, pre_hm, pre_hm_hp):
        """The neck's stride-4 map (24 channels) that every head reads."""
        x = torch.cat([self.adapt(image), self.adapt(pre_img), pre_hm, pre_hm_hp], 1)
        return self.neck(self.encoder(x))

    def forward(self, image, pre_img, pre_hm, pre_hm_hp):
        y = self.features(image, pre_img, pre_hm, pre_hm_hp)
        return {name: head(y) for name, head in self.heads.items()}

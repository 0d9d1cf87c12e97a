"""Adaptive separable convolution network (Niklaus et al. 2017, "sepconv-slomo"), interpslam's version.

The network is a U-Net encoder-decoder (average pooling, bilinear upsampling with
align_corners=True, skip connections added) whose four subnets predict, per pixel, a vertical and a
horizontal 1-D kernel of size K for each input frame (kv0, kh0, kv1, kh1). The output frame is

    out(y, x) = sum_{i,j} kv0(y,x)[i] kh0(y,x)[j] I0(y+i-K/2, x+j-K/2)
              + sum_{i,j} kv1(y,x)[i] kh1(y,x)[j] I1(y+i-K/2, x+j-K/2)

on replicate-padded inputs. Inputs are BGR in [0, 1], NCHW, both frames of the same size, a multiple
of 32 in height and width.

Two configurations:
  * slim (the shipped model): encoder widths 8-16-32-64-128, subnets of width 16, K=17 and the last
    subnet convolution at HALF resolution: the network returns kernel maps at H/2 x W/2 and the
    x2 bilinear upsampling (align_corners=True) is done by the separable-convolution kernel
    (in C++: src/interpolation/separable_conv.cpp), because OpenCV DNN's Resize layer is slow.
  * published: widths 32-64-128-256-512, subnets of width 64, K=51, upsampling then the last
    convolution at full resolution (the architecture of the "network-l1"/"network-lf" weights of
    sniklaus/pytorch-sepconv); its kernel maps come at full resolution.

`forward` returns only the kernel maps (what is exported to ONNX); `synthesize` applies them.
"""
import math

import torch
import torch.nn as nn
import torch.nn.functional as F


def _triple_conv(cin, cout):
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, 1, 1), nn.ReLU(inplace=False),
        nn.Conv2d(cout, cout, 3, 1, 1), nn.ReLU(inplace=False),
        nn.Conv2d(cout, cout, 3, 1, 1), nn.ReLU(inplace=False))


def _up(c):
    # index 0 is the (parameter-free) upsampling, 1 the convolution: same indices as the published net
    return nn.Sequential(
        nn.Upsample(scale_factor=2, mode='bilinear', align_corners=True),
        nn.Conv2d(c, c, 3, 1, 1), nn.ReLU(inplace=False))


def _kernel_head(cin, k, half_res):
    layers = [nn.Conv2d(cin, cin, 3, 1, 1), nn.ReLU(inplace=False),
              nn.Conv2d(cin, cin, 3, 1, 1), nn.ReLU(inplace=False),
              nn.Conv2d(cin, k, 3, 1, 1), nn.ReLU(inplace=False)]
    if not half_res:
        layers.append(nn.Upsample(scale_factor=2, mode='bilinear', align_corners=True))
    layers.append(nn.Conv2d(k, k, 3, 1, 1))
    return nn.Sequential(*layers)


class SepconvNet(nn.Module):
    def __init__(self, widths=(8, 16, 32, 64, 128), k=17, half_res=True):
        super().__init__()
        assert len(widths) == 5 and k % 2 == 1
        self.k = k
        self.widths = tuple(widths)
        self.half_res = half_res
        w = widths
        self.enc1 = _triple_conv(6, w[0])
        self.enc2 = _triple_conv(w[0], w[1])
        self.enc3 = _triple_conv(w[1], w[2])
        self.enc4 = _triple_conv(w[2], w[3])
        self.enc5 = _triple_conv(w[3], w[4])
        self.dec5 = _triple_conv(w[4], w[4])
        self.dec4 = _triple_conv(w[4], w[3])
        self.dec3 = _triple_conv(w[3], w[2])
        self.dec2 = _triple_conv(w[2], w[1])
        self.up5 = _up(w[4])
        self.up4 = _up(w[3])
        self.up3 = _up(w[2])
        self.up2 = _up(w[1])
        self.kv0 = _kernel_head(w[1], k, half_res)
        self.kh0 = _kernel_head(w[1], k, half_res)
        self.kv1 = _kernel_head(w[1], k, half_res)
        self.kh1 = _kernel_head(w[1], k, half_res)

    def init_as_blend(self, scale=0.05):
        """Start close to a cross-fade: each head's last conv gets small weights and a bias that is a
        centred delta (vertical 1, horizontal 0.5), so out ~ 0.5 I0 + 0.5 I1 at step 0."""
        c = self.k // 2
        for head, value in ((self.kv0, 1.0), (self.kh0, 0.5), (self.kv1, 1.0), (self.kh1, 0.5)):
            last = head[-1]
            with torch.no_grad():
                last.weight.mul_(scale)
                last.bias.zero_()
                last.bias[c] = value

    def forward(self, i0, i1):
        pool = lambda t: F.avg_pool2d(t, 2, 2)
        c1 = self.enc1(torch.cat([i0, i1], 1))
        c2 = self.enc2(pool(c1))
        c3 = self.enc3(pool(c2))
        c4 = self.enc4(pool(c3))
        c5 = self.enc5(pool(c4))
        d5 = self.up5(self.dec5(pool(c5)))
        d4 = self.up4(self.dec4(d5 + c5))
        d3 = self.up3(self.dec3(d4 + c4))
        d2 = self.up2(self.dec2(d3 + c3))
        f = d2 + c2
        return self.kv0(f), self.kh0(f), self.kv1(f), self.kh1(f)

    def full_res(self, maps, height, width):
        """Kernel maps at the output resolution (x2 bilinear, align_corners=True, when half_res)."""
        if not self.half_res:
            return maps
        return tuple(F.interpolate(m, size=(height, width), mode='bilinear', align_corners=True) for m in maps)

    def synthesize(self, i0, i1):
        kv0, kh0, kv1, kh1 = self.full_res(self.forward(i0, i1), i0.shape[2], i0.shape[3])
        return separable_local_conv(i0, kv0, kh0) + separable_local_conv(i1, kv1, kh1)


def separable_local_conv(img, kv, kh):
    """Reference separable local convolution: img (B,C,H,W) replicate-padded by K/2 inside;
    kv, kh (B,K,H,W) at the output resolution."""
    k = kv.shape[1]
    p = k // 2
    h, w = img.shape[2], img.shape[3]
    pad = F.pad(img, [p, p, p, p], mode='replicate')
    khp = kh.permute(0, 2, 3, 1).unsqueeze(1)  # (B,1,H,W,K)
    out = 0
    for i in range(k):
        rows = pad[:, :, i:i + h, :].unfold(3, k, 1)  # (B,C,H,W,K) view: rows[..., x, j] = pad[y+i, x+j]
        out = out + kv[:, i:i + 1] * (rows * khp).sum(-1)
    return out


def slim(k=17):
    return SepconvNet(widths=(8, 16, 32, 64, 128), k=k, half_res=True)


def published():
    return SepconvNet(widths=(32, 64, 128, 256, 512), k=51, half_res=False)


# --- the published state dict (sniklaus/pytorch-sepconv network-l1 / network-lf) -----------------
# Its keys are "module<Name>.<index>.<weight|bias>" (newer copies of run.py rename "module" to "net"
# when loading; both spellings are accepted here). Sequential indices are the same as ours.
_PUBLISHED_NAMES = {
    'Conv1': 'enc1', 'Conv2': 'enc2', 'Conv3': 'enc3', 'Conv4': 'enc4', 'Conv5': 'enc5',
    'Deconv5': 'dec5', 'Deconv4': 'dec4', 'Deconv3': 'dec3', 'Deconv2': 'dec2',
    'Upsample5': 'up5', 'Upsample4': 'up4', 'Upsample3': 'up3', 'Upsample2': 'up2',
    # Vertical1/Horizontal1 filter the FIRST frame, Vertical2/Horizontal2 the second.
    'Vertical1': 'kv0', 'Horizontal1': 'kh0', 'Vertical2': 'kv1', 'Horizontal2': 'kh1',
}


def map_published_state_dict(state):
    out = {}
    for key, value in state.items():
        head, _, rest = key.partition('.')
        for prefix in ('module', 'net'):
            if head.startswith(prefix) and head[len(prefix):] in _PUBLISHED_NAMES:
                out[_PUBLISHED_NAMES[head[len(prefix):]] + '.' + rest] = value
                break
        else:
            raise KeyError('unexpected key in a published sepconv state dict: ' + key)
    return out


def published_state_dict_like(net):
    """The inverse mapping (our names -> "module..." names): used to test the converter without the
    real weights, by saving a randomly initialized published-shape net under the published names."""
    inverse = {v: k for k, v in _PUBLISHED_NAMES.items()}
    out = {}
    for key, value in net.state_dict().items():
        head, _, rest = key.partition('.')
        out['module' + inverse[head] + '.' + rest] = value
    return out


def gmacs(net, height, width):
    """Multiply-adds of the encoder-decoder (convolutions only), in GMAC."""
    total = 0
    hooks = []

    def hook(mod, inp, out):
        nonlocal total
        total += out.numel() * mod.in_channels * mod.kernel_size[0] * mod.kernel_size[1]

    for m in net.modules():
        if isinstance(m, nn.Conv2d):
            hooks.append(m.register_forward_hook(hook))
    with torch.no_grad():
        net(torch.zeros(1, 3, height, width), torch.zeros(1, 3, height, width))
    for h in hooks:
        h.remove()
    return total / 1e9


def pad_to_multiple(h, w, m=32):
    return int(math.ceil(h / m) * m), int(math.ceil(w / m) * m)

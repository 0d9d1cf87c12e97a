#!/usr/bin/python3
"""PSNR / SSIM of frame interpolators on held-out triplets (frames i, i+1, i+2 of a TUM-layout
sequence: frame i+1 is the true middle of i and i+2).

  /usr/bin/python3 tools/eval_interpolation.py --model models/sepconv-slim-k17.onnx \
      --seq /tmp/test_spin_99 ../shared/data/7scenes-a --every 10 [--cli build-sep/interpslam]

Methods: blend (cross-fade), blend+R (cross-fade of the pair pre-aligned by the rotation hint),
sepconv (raw pair), sepconv+R (pre-aligned: what SepconvInterpolator does with a hint), and, with
--cli, flow+R (the C++ flow interpolator through `interpslam interp --interpolator flow`). The hint
R_10 is the ground-truth rotation between frames i and i+2. The sepconv path is the ONNX file run
by OpenCV DNN plus the PyTorch reference separable convolution (the C++ kernel matches it, see
tests/unit/sepconv_test.cpp). Triplets are split into slow (rotation moves the image by at most
8 px to the middle) and fast.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sepconv_data as sd  # noqa: E402
import sepconv_model as sm  # noqa: E402


def psnr(a, b):
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return 10 * np.log10(255.0 ** 2 / max(mse, 1e-10))


def ssim(a, b):
    """Gaussian-window SSIM (sigma 1.5) on the grey images."""
    x = cv2.cvtColor(a, cv2.COLOR_BGR2GRAY).astype(np.float64)
    y = cv2.cvtColor(b, cv2.COLOR_BGR2GRAY).astype(np.float64)
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    blur = lambda m: cv2.GaussianBlur(m, (11, 11), 1.5)
    mx, my = blur(x), blur(y)
    sxx, syy, sxy = blur(x * x) - mx * mx, blur(y * y) - my * my, blur(x * y) - mx * my
    s = ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx * mx + my * my + c1) * (sxx + syy + c2))
    return float(s.mean())


class OnnxSepconv:
    def __init__(self, path):
        self.net = cv2.dnn.readNetFromONNX(path)

    def __call__(self, img0, img1):
        h, w = img0.shape[:2]
        hn, wn = sm.pad_to_multiple(h, w)
        pad = lambda im: cv2.copyMakeBorder(im, 0, hn - h, 0, wn - w, cv2.BORDER_REPLICATE)
        t = [torch.from_numpy(pad(im).transpose(2, 0, 1).astype(np.float32) / 255.0)[None] for im in (img0, img1)]
        self.net.setInput(torch.cat(t, 1).numpy())
        maps = [torch.from_numpy(m) for m in self.net.forward(['kv0', 'kh0', 'kv1', 'kh1'])]
        if maps[0].shape[2] != hn:
            maps = [F.interpolate(m, size=(hn, wn), mode='bilinear', align_corners=True) for m in maps]
        with torch.no_grad():
            out = sm.separable_local_conv(t[0], maps[0], maps[1]) + sm.separable_local_conv(t[1], maps[2], maps[3])
        out = out[0].numpy().transpose(1, 2, 0)[:h, :w]
        return np.clip(np.rint(out * 255.0), 0, 255).astype(np.uint8)


def flow_cli(cli, folder, img0, img1, R):
    with tempfile.TemporaryDirectory() as tmp:
        a, b, o = (os.path.join(tmp, n) for n in ('a.png', 'b.png', 'o.png'))
        cv2.imwrite(a, img0)
        cv2.imwrite(b, img1)
        rvec = cv2.Rodrigues(R)[0].ravel()
        cmd = [cli, 'interp', a, b, '--out', o, '--interpolator', 'flow',
               '--settings', os.path.join(folder, 'settings.yaml'),
               '--rotation', ','.join(f'{v:.9f}' for v in rvec)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError('flow CLI failed: ' + r.stdout + r.stderr)
        return cv2.imread(o, cv2.IMREAD_COLOR)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--model', default='models/sepconv-slim-k17.onnx')
    ap.add_argument('--seq', nargs='+', required=True, help='TUM-layout folders with groundtruth.txt')
    ap.add_argument('--every', type=int, default=10, help='use every n-th triplet')
    ap.add_argument('--cli', help='interpslam binary: adds flow+R')
    ap.add_argument('--slow-px', type=float, default=8.0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    sep = OnnxSepconv(args.model)
    methods = ['blend', 'blend+R', 'sepconv', 'sepconv+R'] + (['flow+R'] if args.cli else [])
    print('| sequence | triplets | motion to middle (px, median) | ' + ' | '.join(f'{m} PSNR / SSIM' for m in methods) + ' |')
    print('|---|---|---|' + '---|' * len(methods))
    for folder in args.seq:
        seq = sd.TumSequence(folder)
        f = seq.K[0, 0]
        rows = {'slow': [], 'fast': []}
        for i in range(0, len(seq) - 2, args.every):
            R = seq.R_10(i, i + 2)
            if R is None:
                continue
            px = sd.rotation_angle(R) * f / 2
            i0, mid, i1 = seq.image(i), seq.image(i + 1), seq.image(i + 2)
            a0, a1 = sd.prealign(i0, i1, seq.K, R)
            outs = {'blend': cv2.addWeighted(i0, 0.5, i1, 0.5, 0), 'blend+R': cv2.addWeighted(a0, 0.5, a1, 0.5, 0),
                    'sepconv': sep(i0, i1), 'sepconv+R': sep(a0, a1)}
            if args.cli:
                outs['flow+R'] = flow_cli(args.cli, folder, i0, i1, R)
            scores = {m: (psnr(outs[m], mid), ssim(outs[m], mid)) for m in methods}
            rows['slow' if px <= args.slow_px else 'fast'].append((px, scores))
            seq._cache.clear()
        name = os.path.basename(os.path.normpath(folder))
        for part in ('slow', 'fast'):
            r = rows[part]
            if not r:
                continue
            cells = []
            for m in methods:
                p = np.mean([s[m][0] for _, s in r])
                q = np.mean([s[m][1] for _, s in r])
                cells.append(f'{p:.2f} / {q:.3f}')
            print(f'| {name} ({part}) | {len(r)} | {np.median([px for px, _ in r]):.1f} | ' + ' | '.join(cells) + ' |',
                  flush=True)


if __name__ == '__main__':
    main()

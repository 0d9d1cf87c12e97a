#!/usr/bin/python3
"""Train the slim sepconv network on frame triplets (I0, I_mid, I1) of TUM-layout sequences.

  /usr/bin/python3 tools/train_sepconv.py --data /tmp/train_spin /tmp/train_pioneer \
      --out /tmp/sepconv-ckpt.pt --minutes 30

Render the sequences with `interpslam synth` (e.g. spin at --rate 0.05, 320x240): frames
(i, i+1, i+2) are a triplet whose middle is exact. A fraction of the samples (--prealign) is
pre-aligned by the ground-truth rotation (perturbed by --hint-noise rad, as a tracker prediction
would be) so the network learns the residual motion after the R-only homography; the others are
raw pairs whose rotation moves the image by at most --raw-max-px to the middle (what the kernels
can reach), so the network also serves without a hint and as the coarse pass of coarse-to-fine.
L1 loss on random crops, Adam, fixed seed, one thread; checkpoints as it goes and resumes.
"""
import argparse
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sepconv_data as sd  # noqa: E402
import sepconv_model as sm  # noqa: E402


def make_sample(rng, seqs, crop, args):
    while True:
        seq = seqs[rng.integers(len(seqs))]
        i = int(rng.integers(len(seq) - 2))
        R = seq.R_10(i, i + 2)
        if R is None:
            continue
        f = seq.K[0, 0]
        motion_px = sd.rotation_angle(R) * f / 2  # to the middle
        img0, mid, img1 = seq.image(i), seq.image(i + 1), seq.image(i + 2)
        if rng.random() < args.prealign:
            hint = sd.random_rotation(rng, args.hint_noise) @ R
            img0, img1 = sd.prealign(img0, img1, seq.K, hint)
        elif motion_px > args.raw_max_px:
            continue
        h, w = img0.shape[:2]
        y = int(rng.integers(h - crop + 1))
        x = int(rng.integers(w - crop + 1))
        trip = [a[y:y + crop, x:x + crop] for a in (img0, mid, img1)]
        if rng.random() < 0.5:
            trip = [a[:, ::-1] for a in trip]
        if rng.random() < 0.5:
            trip = [a[::-1, :] for a in trip]
        if rng.random() < 0.5:
            trip = trip[::-1]
        return [np.ascontiguousarray(a.transpose(2, 0, 1)).astype(np.float32) / 255.0 for a in trip]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--data', nargs='+', required=True, help='TUM-layout sequence folders')
    ap.add_argument('--out', required=True, help='checkpoint file (resumed when present)')
    ap.add_argument('--k', type=int, default=17)
    ap.add_argument('--crop', type=int, default=128)
    ap.add_argument('--batch', type=int, default=6)
    ap.add_argument('--lr', type=float, default=1e-3)
    ap.add_argument('--minutes', type=float, default=30.0, help='wall-time budget of this run')
    ap.add_argument('--max-iters', type=int, default=100000)
    ap.add_argument('--prealign', type=float, default=0.6)
    ap.add_argument('--hint-noise', type=float, default=0.004, help='rad, per axis')
    ap.add_argument('--raw-max-px', type=float, default=7.0)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--set-lr', type=float, help='on resume: override the learning rate of the checkpoint')
    args = ap.parse_args()

    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    seqs = [sd.TumSequence(d) for d in args.data]
    net = sm.slim(args.k)
    net.init_as_blend()
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    it = 0
    elapsed_before = 0.0
    if os.path.exists(args.out):
        ck = torch.load(args.out)
        net.load_state_dict(ck['model'])
        opt.load_state_dict(ck['opt'])
        it = ck['iter']
        elapsed_before = ck.get('seconds', 0.0)
        rng = np.random.default_rng(args.seed + it)
        if args.set_lr:
            for g in opt.param_groups:
                g['lr'] = args.set_lr
        print('resumed at iter', it, flush=True)
    start = time.time()
    running = None
    while it < args.max_iters and time.time() - start < args.minutes * 60:
        batch = [make_sample(rng, seqs, args.crop, args) for _ in range(args.batch)]
        i0, mid, i1 = (torch.from_numpy(np.stack([b[j] for b in batch])) for j in range(3))
        if it == int(0.8 * args.max_iters):
            for g in opt.param_groups:
                g['lr'] *= 0.3
        out = net.synthesize(i0, i1)
        loss = (out - mid).abs().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        it += 1
        blend = (0.5 * (i0 + i1) - mid).abs().mean().item()
        running = loss.item() / max(blend, 1e-6) if running is None else 0.98 * running + 0.02 * loss.item() / max(blend, 1e-6)
        if it % 25 == 0:
            print(f'iter {it} loss {loss.item():.4f} blend {blend:.4f} ratio(avg) {running:.3f} '
                  f't {time.time() - start:.0f}s', flush=True)
        if it % 100 == 0:
            tmp = args.out + '.tmp'
            torch.save({'model': net.state_dict(), 'opt': opt.state_dict(), 'iter': it, 'k': args.k,
                        'seconds': elapsed_before + time.time() - start}, tmp)
            os.replace(tmp, args.out)
    tmp = args.out + '.tmp'
    torch.save({'model': net.state_dict(), 'opt': opt.state_dict(), 'iter': it, 'k': args.k,
                'seconds': elapsed_before + time.time() - start}, tmp)
    os.replace(tmp, args.out)
    print('done at iter', it, 'total training seconds', elapsed_before + time.time() - start, flush=True)


if __name__ == '__main__':
    main()

"""Frame triplets from TUM/KITTI-layout sequence folders, and the rotation pre-alignment.

A triplet is frames (i, i+1, i+2) of a sequence: frame i+1 is the true middle (in time) of frames
i and i+2. The rotation hint R_10 (x_1 = R_10 x_0, camera 0 -> camera 1) comes from the ground
truth here; in the SLAM system it is the tracker's prediction.

Pre-alignment (the same in C++, src/interpolation/sepconv_interpolator.cpp): both frames are warped
by rotation-only homographies into the view of the camera rotated half-way (t-way in general):
R_t0 = exp(t log R_10), H_t0 = K R_t0 K^-1 for frame 0 and H_t1 = K R_t0 R_10^T K^-1 for frame 1.
Pixels a warp leaves without source are taken from the other warped frame where it has them.
"""
import os

import cv2
import numpy as np


def read_settings_intrinsics(path):
    vals = {}
    with open(path) as f:
        for line in f:
            line = line.split('#', 1)[0].strip()
            if ':' not in line:
                continue
            key, _, val = line.partition(':')
            try:
                vals[key.strip()] = float(val)
            except ValueError:
                pass
    return np.array([[vals['Camera.fx'], 0, vals['Camera.cx']],
                     [0, vals['Camera.fy'], vals['Camera.cy']],
                     [0, 0, 1]], dtype=np.float64)


def quat_to_R(qx, qy, qz, qw):
    q = np.array([qw, qx, qy, qz], dtype=np.float64)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _read_list(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith('#') or not line.strip():
                continue
            rows.append(line.split())
    return rows


class TumSequence:
    """rgb.txt + groundtruth.txt (+ settings.yaml for K). Ground truth is matched to each image by
    the nearest timestamp (within 20 ms)."""

    def __init__(self, folder, K=None):
        self.folder = folder
        rgb = _read_list(os.path.join(folder, 'rgb.txt'))
        self.stamps = np.array([float(r[0]) for r in rgb])
        self.files = [os.path.join(folder, r[1]) for r in rgb]
        gt = _read_list(os.path.join(folder, 'groundtruth.txt'))
        gt_t = np.array([float(r[0]) for r in gt])
        self.R_wc = []
        for t in self.stamps:
            j = int(np.argmin(np.abs(gt_t - t)))
            if abs(gt_t[j] - t) > 0.02:
                self.R_wc.append(None)
            else:
                self.R_wc.append(quat_to_R(*[float(v) for v in gt[j][4:8]]))
        settings = os.path.join(folder, 'settings.yaml')
        self.K = K if K is not None else read_settings_intrinsics(settings)
        self._cache = {}

    def __len__(self):
        return len(self.files)

    def image(self, i):
        if i not in self._cache:
            img = cv2.imread(self.files[i], cv2.IMREAD_COLOR)
            if img is None:
                raise IOError('cannot read ' + self.files[i])
            self._cache[i] = img
        return self._cache[i]

    def R_10(self, i0, i1):
        """x_1 = R_10 x_0 between frames i0 and i1 (camera coordinates)."""
        a, b = self.R_wc[i0], self.R_wc[i1]
        if a is None or b is None:
            return None
        return b.T @ a


def rotation_angle(R):
    return float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


def rotation_power(R, t):
    rvec, _ = cv2.Rodrigues(R)
    out, _ = cv2.Rodrigues(rvec * t)
    return out


def prealign(img0, img1, K, R_10, t=0.5):
    """Warp both frames into the view rotated t of the way from camera 0 to camera 1."""
    h, w = img0.shape[:2]
    R_t0 = rotation_power(R_10, t)
    R_t1 = R_t0 @ R_10.T
    Kinv = np.linalg.inv(K)
    H0 = K @ R_t0 @ Kinv
    H1 = K @ R_t1 @ Kinv
    flags = cv2.INTER_LINEAR
    w0 = cv2.warpPerspective(img0, H0, (w, h), flags=flags, borderMode=cv2.BORDER_REPLICATE)
    w1 = cv2.warpPerspective(img1, H1, (w, h), flags=flags, borderMode=cv2.BORDER_REPLICATE)
    ones = np.ones((h, w), np.float32)
    m0 = cv2.warpPerspective(ones, H0, (w, h), flags=flags, borderMode=cv2.BORDER_CONSTANT) > 0.999
    m1 = cv2.warpPerspective(ones, H1, (w, h), flags=flags, borderMode=cv2.BORDER_CONSTANT) > 0.999
    fill0 = (~m0) & m1
    fill1 = (~m1) & m0
    w0 = w0.copy()
    w1 = w1.copy()
    w0[fill0] = w1[fill0]
    w1[fill1] = w0[fill1]
    return w0, w1


def random_rotation(rng, sigma):
    rvec = rng.normal(0, sigma, size=3)
    R, _ = cv2.Rodrigues(rvec)
    return R

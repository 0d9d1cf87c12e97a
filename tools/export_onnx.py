#!/usr/bin/python3
"""Export a sepconv encoder-decoder (up to the four kernel maps) to ONNX for OpenCV DNN.

  # our trained slim model (checkpoint of tools/train_sepconv.py) -> the shipped file
  /usr/bin/python3 tools/export_onnx.py --checkpoint /tmp/sepconv-k17.pt --out models/sepconv-slim-k17.onnx

  # the published sepconv-slomo weights (sniklaus/pytorch-sepconv, K=51), see tools/README.md
  /usr/bin/python3 tools/export_onnx.py --published network-lf.pytorch --out models/sepconv-lf-k51.onnx

  # the small test fixture of tests/unit/sepconv_test.cpp (fixed random weights, 64x64)
  /usr/bin/python3 tools/export_onnx.py --fixture tests/fixtures/sepconv

The ONNX graph: one input "frames" (1, 6, H, W) = the two frames concatenated on channels, each
BGR in [0, 1]; four outputs "kv0", "kh0", "kv1", "kh1" of shape (1, K, H/2, W/2) (slim: the last
subnet convolution runs at half resolution; the C++ kernel upsamples x2, align_corners=True) or
(1, K, H, W) (published: upsampling and last convolution inside the graph). H and W must be
multiples of 32. Opset 11, bilinear upsampling with align_corners=True (what OpenCV 4.6 imports).
The graph is fully convolutional: the C++ side runs it at the padded size of each input.
"""
import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sepconv_model as sm  # noqa: E402


class _Export(torch.nn.Module):
    def __init__(self, net):
        super().__init__()
        self.net = net

    def forward(self, frames):
        return self.net(frames[:, 0:3], frames[:, 3:6])


def _inline_identity_initializers(model):
    """The exporter deduplicates equal parameters (e.g. the delta biases of init_as_blend) into
    Identity nodes on an initializer, which OpenCV 4.6 cannot import: give each its own copy."""
    import onnx
    inits = {t.name: t for t in model.graph.initializer}
    keep = []
    for node in model.graph.node:
        if node.op_type == 'Identity' and node.input[0] in inits:
            copy = onnx.TensorProto()
            copy.CopyFrom(inits[node.input[0]])
            copy.name = node.output[0]
            model.graph.initializer.append(copy)
        else:
            keep.append(node)
    del model.graph.node[:]
    model.graph.node.extend(keep)


def export(net, out, width, height):
    net.eval()
    dummy = torch.zeros(1, 6, height, width)
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    tmp = out + '.tmp'
    with torch.no_grad():
        torch.onnx.export(_Export(net), dummy, tmp, opset_version=11, input_names=['frames'],
                          output_names=['kv0', 'kh0', 'kv1', 'kh1'], do_constant_folding=True)
    try:
        import onnx
        model = onnx.load(tmp)
        _inline_identity_initializers(model)
        for key, value in (('sepconv.K', str(net.k)), ('sepconv.widths', ','.join(map(str, net.widths))),
                           ('sepconv.half_res', str(int(net.half_res)))):
            entry = model.metadata_props.add()
            entry.key, entry.value = key, value
        onnx.save(model, tmp)
    except ImportError:
        pass
    os.replace(tmp, out)
    print(f'wrote {out} ({os.path.getsize(out) / 1e6:.2f} MB, K={net.k}, widths={net.widths}, '
          f'{"half" if net.half_res else "full"}-resolution kernel maps)')


def load_published(path):
    state = torch.load(path, map_location='cpu')
    if isinstance(state, dict) and 'state_dict' in state:
        state = state['state_dict']
    net = sm.published()
    net.load_state_dict(sm.map_published_state_dict(state))
    return net


def check_opencv(net, onnx_path, width, height, seed=1):
    """Runs the exported file in OpenCV DNN and PyTorch on the same random input; returns the
    largest absolute difference relative to the largest kernel value."""
    import cv2
    g = torch.Generator().manual_seed(seed)
    frames = torch.rand(1, 6, height, width, generator=g)
    with torch.no_grad():
        ref = [t.numpy() for t in _Export(net.eval())(frames)]
    cvnet = cv2.dnn.readNetFromONNX(onnx_path)
    cvnet.setInput(frames.numpy())
    got = cvnet.forward(['kv0', 'kh0', 'kv1', 'kh1'])
    scale = max(float(np.abs(r).max()) for r in ref)
    return max(float(np.abs(a - b).max()) for a, b in zip(got, ref)) / scale


def write_f32(path, array):
    """Our raw fixture format: one text line "f32 C H W" then C*H*W little-endian float32 (CHW)."""
    a = np.ascontiguousarray(array, dtype='<f4')
    assert a.ndim == 3
    with open(path, 'wb') as f:
        f.write(f'f32 {a.shape[0]} {a.shape[1]} {a.shape[2]}\n'.encode())
        f.write(a.tobytes())


def make_fixture(folder):
    """Tiny net (widths 4-8-8-16-16, K=17, half-resolution maps) with fixed random weights at
    64x64, two smooth random uint8 BGR frames (PNG), and PyTorch's kernel maps and output."""
    import cv2
    torch.manual_seed(1234)
    net = sm.SepconvNet(widths=(4, 8, 8, 16, 16), k=17, half_res=True)
    net.init_as_blend(scale=0.5)
    net.eval()
    os.makedirs(folder, exist_ok=True)
    rng = np.random.default_rng(5)
    h = w = 64
    frames = []
    for n in range(2):
        small = rng.integers(0, 256, size=(8, 8, 3)).astype(np.uint8)
        img = cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)
        img = np.roll(img, 3 * n, axis=1)
        cv2.imwrite(os.path.join(folder, f'frame{n}.png'), img)
        frames.append(torch.from_numpy(img.transpose(2, 0, 1).astype(np.float32) / 255.0)[None])
    export(net, os.path.join(folder, 'tiny-k17.onnx'), w, h)
    with torch.no_grad():
        maps = net(frames[0], frames[1])
        out = net.synthesize(frames[0], frames[1])
    for name, m in zip(('kv0', 'kh0', 'kv1', 'kh1'), maps):
        write_f32(os.path.join(folder, name + '.f32'), m[0].numpy())
    write_f32(os.path.join(folder, 'output.f32'), out[0].numpy())
    err = check_opencv(net, os.path.join(folder, 'tiny-k17.onnx'), w, h)
    print(f'fixture in {folder}: OpenCV DNN vs PyTorch kernel maps, max relative difference {err:.2e}')


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument('--checkpoint', help='checkpoint of tools/train_sepconv.py (slim net)')
    src.add_argument('--published', help='network-lf.pytorch / network-l1.pytorch of sniklaus/pytorch-sepconv')
    src.add_argument('--random-published', action='store_true',
                     help='randomly initialized net of the published shapes, saved under the published '
                          'state-dict names and converted back (tests the converter without the weights)')
    src.add_argument('--fixture', metavar='DIR', help='write the unit-test fixture into DIR')
    ap.add_argument('--out', help='ONNX file to write')
    ap.add_argument('--size', default='640x480', help='WxH of the dummy input used for export and the check')
    ap.add_argument('--no-check', action='store_true', help='skip the OpenCV DNN vs PyTorch check')
    args = ap.parse_args()
    torch.set_num_threads(1)
    if args.fixture:
        make_fixture(args.fixture)
        return
    if not args.out:
        ap.error('--out is required')
    width, height = (int(v) for v in args.size.lower().split('x'))
    if width % 32 or height % 32:
        ap.error('--size: width and height must be multiples of 32')
    if args.checkpoint:
        ck = torch.load(args.checkpoint, map_location='cpu')
        net = sm.slim(ck.get('k', 17))
        net.load_state_dict(ck['model'])
    elif args.published:
        net = load_published(args.published)
    else:
        torch.manual_seed(0)
        state = sm.published_state_dict_like(sm.published())
        path = args.out + '.random-published.pytorch'
        torch.save(state, path)
        net = load_published(path)
        os.remove(path)
    export(net, args.out, width, height)
    if not args.no_check:
        err = check_opencv(net, args.out, width, height)
        print(f'OpenCV DNN vs PyTorch at {width}x{height}: max relative difference {err:.2e}')


if __name__ == '__main__':
    main()

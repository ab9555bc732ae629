# SPDX-License-Identifier: Apache-2.0
"""The Darknet -> ONNX converter against OpenCV's own Darknet reader, on real images."""
import json
import subprocess

import cv2
import numpy as np
import onnxruntime as ort
import pytest
from safedrive_common.testing import venv_script
from safedrive_detect.converter import convert, convert_to_file, HEADS_METADATA_KEY
from safedrive_detect.darknet import DarknetFormatError
from safedrive_detect.detector import Detector, DetectorConfig
from safedrive_detect.models import bundled_darknet_files, default_model_paths, sample_image
from safedrive_detect.yolo import decode_head

TOLERANCE = 1e-3
# OpenCV's yolo layer zeroes class scores (objectness * class probability) up to this.
OPENCV_CLASS_THRESHOLD = 0.2


def _session(path):
    return ort.InferenceSession(str(path), providers=['CPUExecutionProvider'])


def _opencv_raw_heads(cfg, weights, blob, head_layers):
    """OpenCV's outputs of the convolution feeding each [yolo] layer, plus its yolo outputs."""
    net = cv2.dnn.readNetFromDarknet(str(cfg), str(weights))
    net.setInput(blob)
    names = [f'conv_{index - 1}' for index in head_layers]
    outputs = net.forward(names + [f'yolo_{index}' for index in head_layers])
    return outputs[:len(names)], outputs[len(names):]


def _yolo_layer_indices(cfg):
    sections = [line.strip() for line in open(cfg) if line.strip().startswith('[')]
    return [i - 1 for i, s in enumerate(sections) if s == '[yolo]']


def _real_blobs(kitti_dir):
    """Network inputs made by the detector's own letterbox from real photos."""
    cases = [('bus.jpg', sample_image('bus.jpg'), 416, 416)]
    for frame in ('000003', '000007'):
        cases.append((frame, kitti_dir / 'object' / 'training' / 'image_2' / f'{frame}.png',
                      640, 192))
    cases.append(('0052/0', kitti_dir / 'raw' / '2011_09_26' / '2011_09_26_drive_0052_sync' /
                  'image_02' / 'data' / '0000000000.png', 832, 256))
    for name, path, width, height in cases:
        detector = Detector(DetectorConfig(input_width=width, input_height=height))
        detector.preprocess(np.ascontiguousarray(cv2.imread(str(path))[..., ::-1]))
        yield name, detector._blob.copy()


def test_yolov4_tiny_matches_opencv_on_real_images(kitti_dir):
    cfg, weights, _ = bundled_darknet_files()
    session = _session(default_model_paths()[0])
    heads = json.loads(session.get_modelmeta().custom_metadata_map[HEADS_METADATA_KEY])
    yolo_layers = _yolo_layer_indices(cfg)
    assert len(yolo_layers) == len(heads) == 2
    for name, blob in _real_blobs(kitti_dir):
        ours = session.run(None, {'images': blob})
        raw_cv, yolo_cv = _opencv_raw_heads(cfg, weights, blob, yolo_layers)
        for mine, theirs in zip(ours, raw_cv):
            assert mine.shape == theirs.shape, name
            error = np.abs(mine - theirs).max()
            print(f'{name} {mine.shape}: max |ONNX - OpenCV| raw head = {error:.2e}')
            assert error < TOLERANCE, name
        # Decoded boxes and objectness too (OpenCV: rows (y, x, anchor), coordinates
        # normalised by the input size).
        height, width = blob.shape[2:]
        class_scores_compared = 0
        for raw, head, theirs in zip(ours, heads, yolo_cv):
            boxes, objectness, class_probs = decode_head(raw, head['anchors'],
                                                         head['scale_x_y'], width, height)
            grid_h, grid_w = raw.shape[2:]
            order = np.arange(len(boxes)).reshape(len(head['anchors']), grid_h, grid_w)
            order = order.transpose(1, 2, 0).reshape(-1)
            boxes, objectness = boxes[order], objectness[order]
            centre = np.stack([(boxes[:, 0] + boxes[:, 2]) / 2 / width,
                               (boxes[:, 1] + boxes[:, 3]) / 2 / height,
                               (boxes[:, 2] - boxes[:, 0]) / width,
                               (boxes[:, 3] - boxes[:, 1]) / height], axis=1)
            assert np.abs(centre - theirs[:, :4]).max() < TOLERANCE, name
            assert np.abs(objectness - theirs[:, 4]).max() < TOLERANCE, name
            # OpenCV zeroes class scores below its threshold; compare the ones it keeps.
            scores = objectness[:, None] * class_probs[order]
            kept = theirs[:, 5:] > 0
            assert scores[~kept].max() < OPENCV_CLASS_THRESHOLD + TOLERANCE, name
            if kept.any():
                assert np.abs(scores[kept] - theirs[:, 5:][kept]).max() < TOLERANCE, name
            class_scores_compared += int(kept.sum())
        assert class_scores_compared > 0, name


# A small network with every layer type of the full yolov4.cfg that yolov4-tiny lacks
# (mish, shortcut, SPP max pools, multi-layer routes, a conv without batch norm).
# Each entry: (cfg section text, conv (filters, in_channels, size, batch_norm) or None).
SYNTHETIC = [
    ('[convolutional]\nbatch_normalize=1\nfilters=8\nsize=3\nstride=1\npad=1\nactivation=mish',
     (8, 3, 3, True)),
    ('[convolutional]\nbatch_normalize=1\nfilters=16\nsize=3\nstride=2\npad=1\nactivation=mish',
     (16, 8, 3, True)),
    ('[convolutional]\nbatch_normalize=1\nfilters=8\nsize=1\nstride=1\npad=1\nactivation=mish',
     (8, 16, 1, True)),
    ('[convolutional]\nbatch_normalize=1\nfilters=16\nsize=3\nstride=1\npad=1\nactivation=mish',
     (16, 8, 3, True)),
    ('[shortcut]\nfrom=-3\nactivation=linear', None),
    ('[route]\nlayers=-1\ngroups=2\ngroup_id=1', None),
    ('[route]\nlayers=-1,-3', None),
    ('[maxpool]\nsize=2\nstride=2', None),
    ('[convolutional]\nbatch_normalize=1\nfilters=32\nsize=3\nstride=2\npad=1\n'
     'activation=leaky', (32, 24, 3, True)),
    ('[maxpool]\nstride=1\nsize=5', None),
    ('[route]\nlayers=-2', None),
    ('[maxpool]\nstride=1\nsize=9', None),
    ('[route]\nlayers=-4', None),
    ('[maxpool]\nstride=1\nsize=13', None),
    ('[route]\nlayers=-1,-3,-5,-6', None),
    ('[convolutional]\nbatch_normalize=1\nfilters=16\nsize=1\nstride=1\npad=1\n'
     'activation=leaky', (16, 128, 1, True)),
    ('[convolutional]\nsize=1\nstride=1\npad=1\nfilters=21\nactivation=linear',
     (21, 16, 1, False)),
    ('[yolo]\nmask=3,4,5\nanchors=4,6, 8,10, 12,16, 20,24, 30,40, 50,60\nclasses=2\nnum=6\n'
     'scale_x_y=1.1', None),
    ('[route]\nlayers=-3', None),
    ('[convolutional]\nbatch_normalize=1\nfilters=8\nsize=1\nstride=1\npad=1\n'
     'activation=leaky', (8, 16, 1, True)),
    ('[upsample]\nstride=2', None),
    ('[route]\nlayers=-1, 7', None),
    ('[convolutional]\nsize=1\nstride=1\npad=1\nfilters=21\nactivation=linear',
     (21, 32, 1, False)),
    ('[yolo]\nmask=0,1,2\nanchors=4,6, 8,10, 12,16, 20,24, 30,40, 50,60\nclasses=2\nnum=6',
     None),
]


@pytest.fixture(scope='module')
def synthetic_darknet(tmp_path_factory):
    folder = tmp_path_factory.mktemp('darknet')
    cfg = folder / 'synthetic.cfg'
    cfg.write_text('[net]\nwidth=64\nheight=64\nchannels=3\n\n' +
                   '\n\n'.join(text for text, _ in SYNTHETIC) + '\n')
    rng = np.random.default_rng(7)
    arrays = []
    for _, conv in SYNTHETIC:
        if conv is None:
            continue
        filters, channels, size, batch_norm = conv
        arrays.append(rng.normal(0, 0.1, filters))                       # biases
        if batch_norm:
            arrays.append(rng.uniform(0.5, 1.5, filters))                # scales
            arrays.append(rng.normal(0, 0.1, filters))                   # rolling mean
            arrays.append(rng.uniform(0.5, 2.0, filters))                # rolling variance
        arrays.append(rng.normal(0, 0.3, filters * channels * size * size))
    payload = np.concatenate(arrays).astype('<f4')
    weights = folder / 'synthetic.weights'
    weights.write_bytes(np.array([0, 2, 5], '<i4').tobytes() + np.zeros(1, '<i8').tobytes() +
                        payload.tobytes())
    return cfg, weights, payload


@pytest.mark.parametrize('width,height', [(64, 64), (96, 64)])
def test_full_yolov4_layer_types_match_opencv(synthetic_darknet, tmp_path, width, height):
    cfg, weights, _ = synthetic_darknet
    path = convert_to_file(cfg, weights, tmp_path / 'synthetic.onnx')
    rng = np.random.default_rng(width)
    blob = rng.uniform(0, 1, (1, 3, height, width)).astype(np.float32)
    ours = _session(path).run(None, {'images': blob})
    raw_cv, _ = _opencv_raw_heads(cfg, weights, blob, _yolo_layer_indices(cfg))
    assert [o.shape for o in ours] == [(1, 21, height // 8, width // 8),
                                       (1, 21, height // 4, width // 4)]
    for mine, theirs in zip(ours, raw_cv):
        assert np.abs(mine).max() > 0.1  # not a degenerate all-zero network
        assert np.abs(mine - theirs).max() < TOLERANCE


def test_truncated_weights_name_the_layer(synthetic_darknet, tmp_path):
    cfg, weights, payload = synthetic_darknet
    short = tmp_path / 'short.weights'
    # Cut inside the kernel of the last convolution (layer 22, 21 x 32 weights).
    short.write_bytes(weights.read_bytes()[:-4 * 100])
    with pytest.raises(DarknetFormatError, match=r'layer22_convolutional.*only \d+ remain'):
        convert(cfg, short)


def test_weights_of_another_cfg_are_rejected(synthetic_darknet, tmp_path):
    cfg, weights, _ = synthetic_darknet
    longer = tmp_path / 'long.weights'
    longer.write_bytes(weights.read_bytes() + np.zeros(10, '<f4').tobytes())
    with pytest.raises(DarknetFormatError, match='10 float32 values left over'):
        convert(cfg, longer)


def test_command_line_converts_and_reports_errors(synthetic_darknet, tmp_path):
    cfg, weights, _ = synthetic_darknet
    out = tmp_path / 'cli.onnx'
    done = subprocess.run([venv_script('safedrive-darknet2onnx'), str(cfg), str(weights),
                           '-o', str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 0
    bad = tmp_path / 'bad.weights'
    bad.write_bytes(weights.read_bytes()[:2000])
    done = subprocess.run([venv_script('safedrive-darknet2onnx'), str(cfg), str(bad),
                           '-o', str(tmp_path / 'x.onnx')], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    assert 'truncated or mismatched at layer' in done.stderr
    assert 'Traceback' not in done.stderr


def test_unsupported_layer_is_named(tmp_path):
    cfg = tmp_path / 'odd.cfg'
    cfg.write_text('[net]\nwidth=32\nheight=32\n\n[local]\nfilters=4\n')
    weights = tmp_path / 'odd.weights'
    weights.write_bytes(np.zeros(5, '<i4').tobytes())
    with pytest.raises(DarknetFormatError, match=r'layer0_local .*unsupported layer type'):
        convert(cfg, weights)

# SPDX-License-Identifier: Apache-2.0
"""INT8 against fp32 on real frames the quantization never saw, and a broken one caught.

Split: the INT8 model is calibrated on the KITTI object frames and raw drive 0002
(quantize.DEFAULT_CALIBRATION); it is judged here on raw drive 0052 (another drive, every
second frame: 39 frames, about 260 fp32 boxes in dense traffic).
"""
import cv2
import numpy as np
import onnx
import pytest
from safedrive_detect.accuracy import agreement, raw_frames
from safedrive_detect.detector import Detector, DetectorConfig
from safedrive_detect.models import default_model_paths
from safedrive_detect.quantize import (calibration_images, head_convolutions, quantization_info,
                                       QuantizationError, quantize)

MIN_KEPT = 0.95       # fraction of fp32's boxes INT8 finds again (same class, IoU >= 0.5)
MIN_MEAN_IOU = 0.9


def acceptable(found, total, mean_iou):
    return found / total >= MIN_KEPT and mean_iou >= MIN_MEAN_IOU


@pytest.fixture(scope='module')
def unseen_frames(kitti_dir):
    return [rgb for _, rgb, _ in raw_frames(kitti_dir, '2011_09_26_drive_0052_sync', 2)]


@pytest.fixture(scope='module')
def fp32_boxes(unseen_frames):
    detector = Detector(DetectorConfig(precision='fp32'))
    return [detector.detect(rgb) for rgb in unseen_frames]


def _kept(model_path, unseen_frames, fp32_boxes):
    detector = Detector(DetectorConfig(model_path=str(model_path), threads=2))
    return agreement(fp32_boxes, [detector.detect(rgb) for rgb in unseen_frames])


def test_default_int8_model_keeps_fp32_detections_on_an_unseen_drive(
        unseen_frames, fp32_boxes):
    config = DetectorConfig(precision='int8')
    int8_path, _ = default_model_paths('int8', (config.input_width, config.input_height))
    info = quantization_info(int8_path)
    assert info['format'] == 'int8'
    assert not any('0052' in path for path in info['calibration'])   # really unseen
    found, total, mean_iou = _kept(int8_path, unseen_frames, fp32_boxes)
    print(f'INT8 finds {found}/{total} = {found / total:.3f} of fp32 boxes, '
          f'mean IoU {mean_iou:.3f}')
    assert total > 150
    assert acceptable(found, total, mean_iou)


def test_heads_stay_float_and_the_rest_is_int8():
    config = DetectorConfig()
    int8_path, _ = default_model_paths('int8', (config.input_width, config.input_height))
    model = onnx.load(str(int8_path))
    heads = head_convolutions(model)
    assert len(heads) == 2          # YOLOv4-tiny: two [yolo] layers
    initializers = {i.name: i for i in model.graph.initializer}
    by_name = {n.name: n for n in model.graph.node}
    for head in heads:
        weight = initializers[by_name[head].input[1]]
        assert weight.data_type == onnx.TensorProto.FLOAT   # a float kernel, no DQ in front
    weights_int8 = [i for i in model.graph.initializer
                    if i.data_type == onnx.TensorProto.INT8 and len(i.dims) == 4]
    convs = [n for n in model.graph.node if n.op_type == 'Conv']
    assert len(weights_int8) == len(convs) - len(heads)     # every other kernel is int8
    assert sum(n.op_type == 'QuantizeLinear' for n in model.graph.node) >= len(convs) - 2


def test_a_broken_calibration_fails_the_accuracy_check(tmp_path, unseen_frames, fp32_boxes):
    # Flat grey frames give every activation a near-zero range: real images saturate.
    folder = tmp_path / 'flat'
    folder.mkdir()
    for i in range(3):
        cv2.imwrite(str(folder / f'{i}.png'), np.full((375, 1242, 3), 100 + i, np.uint8))
    fp32_path, _ = default_model_paths('fp32')
    broken = quantize(fp32_path, tmp_path / 'broken.onnx', [folder], frames=3)
    found, total, mean_iou = _kept(broken, unseen_frames[::3], fp32_boxes[::3])
    print(f'broken INT8 finds {found}/{total} of fp32 boxes, mean IoU {mean_iou:.3f}')
    assert not acceptable(found, total, mean_iou)


def test_bad_inputs_are_named(tmp_path):
    with pytest.raises(QuantizationError, match='not a directory'):
        calibration_images([tmp_path / 'missing'], 30)
    (tmp_path / 'empty').mkdir()
    with pytest.raises(QuantizationError, match='no .png/.jpg images'):
        calibration_images([tmp_path / 'empty'], 30)
    with pytest.raises(QuantizationError, match='file not found'):
        quantize(tmp_path / 'none.onnx', tmp_path / 'out.onnx')

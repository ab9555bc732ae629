# SPDX-License-Identifier: Apache-2.0
"""Letterbox geometry, head decoding and NMS on hand-made inputs."""
import numpy as np
import pytest
from safedrive_detect.yolo import (class_aware_nms, decode_head, iou_matrix,
                                   letterbox_geometry, nms)


def test_letterbox_keeps_aspect_and_centres():
    scale, new_w, new_h, left, top = letterbox_geometry(1242, 375, 640, 192)
    assert scale == pytest.approx(192 / 375)
    assert (new_w, new_h) == (636, 192)
    assert (left, top) == (2, 0)
    scale, new_w, new_h, left, top = letterbox_geometry(810, 1080, 640, 192)
    assert new_h == 192 and new_w == 144 and left == (640 - 144) // 2 and top == 0


def test_decode_places_one_confident_cell():
    anchors = [[10, 20], [30, 40]]
    classes = 3
    raw = np.full((1, 2 * (5 + classes), 6, 20), -10.0, np.float32)  # 640x192 at stride 32
    a, row, col = 1, 2, 5
    base = a * (5 + classes)
    raw[0, base + 0, row, col] = 0.0      # sigmoid 0.5: centre of the cell
    raw[0, base + 1, row, col] = 0.0
    raw[0, base + 2, row, col] = np.log(2.0)   # twice the anchor
    raw[0, base + 3, row, col] = 0.0
    raw[0, base + 4, row, col] = 10.0     # objectness ~ 1
    raw[0, base + 5 + 2, row, col] = 10.0  # class 2
    boxes, objectness, class_probs = decode_head(raw, anchors, 1.0, 640, 192)
    assert boxes.shape == (2 * 6 * 20, 4)
    best = int(np.argmax(objectness))
    assert best == (a * 6 + row) * 20 + col
    centre_x, centre_y = (col + 0.5) * 32, (row + 0.5) * 32
    np.testing.assert_allclose(boxes[best], [centre_x - 30, centre_y - 20,
                                             centre_x + 30, centre_y + 20], atol=1e-3)
    assert np.argmax(class_probs[best]) == 2
    assert objectness[best] > 0.99 and np.sort(objectness)[-2] < 1e-4


def test_scale_x_y_lets_centres_reach_the_cell_border():
    raw = np.full((1, 6, 1, 1), 0.0, np.float32)
    raw[0, 0] = 20.0   # sigmoid -> 1
    boxes, _, _ = decode_head(raw, [[8, 8]], 1.2, 32, 32)
    centre_x = (boxes[0, 0] + boxes[0, 2]) / 2
    assert centre_x == pytest.approx((1.2 - 0.1) * 32, abs=1e-3)  # beyond the cell (32 px)


def test_iou_and_nms():
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [20, 20, 30, 30]], float)
    scores = np.array([0.9, 0.8, 0.7])
    assert iou_matrix(boxes[0], boxes[1])[0, 0] == pytest.approx(81 / 119)
    assert nms(boxes, scores, 0.5) == [0, 2]
    assert nms(boxes, scores, 0.7) == [0, 1, 2]
    groups = np.array(['Car', 'Truck', 'Car'])
    assert class_aware_nms(boxes, scores, groups, 0.5) == [0, 1, 2]


def test_frame_gaps_count_missing_frames_from_the_stamps():
    from safedrive_detect.stream import FrameGaps
    gaps = FrameGaps()
    period = 100_000_000
    assert [gaps.add(i * period) for i in range(5)] == [0] * 5
    assert gaps.add(8 * period) == 3          # frames 5, 6, 7 never came
    assert gaps.add(9 * period) == 0
    assert gaps.add(9 * period + 130_000_000) == 0   # jitter is no gap
    assert gaps.add(0) == 0                   # a replay restarted: no gap, period relearnt
    assert gaps.add(5 * period) == 0          # too little history to judge
    assert gaps.missing_total == 3


def test_decoding_only_the_cells_above_the_objectness_threshold_changes_nothing():
    from safedrive_detect.yolo import decode_head_above
    rng = np.random.default_rng(3)
    raw = rng.normal(-2.0, 2.0, (1, 3 * (5 + 7), 6, 20)).astype(np.float32)
    anchors = [[10, 14], [23, 27], [37, 58]]
    boxes, objectness, classes = decode_head(raw, anchors, 1.05, 640, 192)
    keep = np.flatnonzero(objectness >= 0.25)
    assert 0 < keep.size < objectness.size
    ids = np.array([0, 2, 6])
    fast = decode_head_above(raw, anchors, 1.05, 640, 192, 0.25, ids)
    np.testing.assert_allclose(fast[0], boxes[keep], rtol=1e-5, atol=1e-3)
    np.testing.assert_allclose(fast[1], objectness[keep], rtol=1e-6)
    np.testing.assert_allclose(fast[2], classes[keep][:, ids], rtol=1e-6)

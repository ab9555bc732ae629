# SPDX-License-Identifier: Apache-2.0
"""YOLO head decoding, letterboxing and non-maximum suppression (numpy only)."""
import numpy as np


def letterbox_geometry(width, height, input_width, input_height):
    """Scale and padding that fit a width x height image into the network input, aspect kept.

    Returns (scale, new_width, new_height, pad_left, pad_top).
    """
    scale = min(input_width / width, input_height / height)
    new_width = min(input_width, max(1, int(round(width * scale))))
    new_height = min(input_height, max(1, int(round(height * scale))))
    return (scale, new_width, new_height, (input_width - new_width) // 2,
            (input_height - new_height) // 2)


def _sigmoid(x):
    return 1.0 / (1.0 + np.exp(-x))


def decode_head_above(raw, anchors, scale_x_y, input_width, input_height, min_objectness,
                      class_ids):
    """decode_head for the cells whose objectness reaches `min_objectness` only.

    Returns (boxes [K, 4], objectness [K], class probabilities [K, len(class_ids)]) of
    those rows, in decode_head's order. A score is objectness x class probability, so no
    row below the threshold can score above it: the rest need not be decoded (on the
    tiny model at 640x192 about 1 row in 100 passes 0.25).
    """
    anchor_count = len(anchors)
    _, channels, grid_h, grid_w = raw.shape
    values = raw[0].reshape(anchor_count, channels // anchor_count, grid_h * grid_w)
    # sigmoid(t) >= p  <=>  t >= logit(p): compare the raw values, no exp for the rest.
    limit = np.log(min_objectness / (1.0 - min_objectness)) if 0 < min_objectness < 1 \
        else (-np.inf if min_objectness <= 0 else np.inf)
    anchor, cell = np.nonzero(values[:, 4] >= limit)
    picked = values[anchor, :, cell]                      # [K, 5 + C]
    row, column = np.divmod(cell, grid_w)
    stride_x, stride_y = input_width / grid_w, input_height / grid_h
    offset = (scale_x_y - 1.0) / 2.0
    anchors = np.asarray(anchors, dtype=np.float32)[anchor]
    centre_x = (column + _sigmoid(picked[:, 0]) * scale_x_y - offset) * stride_x
    centre_y = (row + _sigmoid(picked[:, 1]) * scale_x_y - offset) * stride_y
    box_w = np.exp(np.minimum(picked[:, 2], 20.0)) * anchors[:, 0]
    box_h = np.exp(np.minimum(picked[:, 3], 20.0)) * anchors[:, 1]
    boxes = np.stack([centre_x - box_w / 2, centre_y - box_h / 2,
                      centre_x + box_w / 2, centre_y + box_h / 2], axis=-1).astype(np.float32)
    return (boxes.reshape(-1, 4), _sigmoid(picked[:, 4]),
            _sigmoid(picked[:, 5:][:, class_ids]).reshape(len(picked), len(class_ids)))


def decode_head(raw, anchors, scale_x_y, input_width, input_height):
    """One raw head [1, A*(5+C), gh, gw] -> (boxes [N, 4] x1y1x2y2 input px, obj [N], cls [N, C]).

    Rows are ordered (anchor, grid row, grid column). Darknet's decoding:
    centre = (grid + sigmoid(t) * s - (s - 1) / 2) * stride, size = anchor * exp(t).
    """
    anchor_count = len(anchors)
    _, channels, grid_h, grid_w = raw.shape
    values = raw[0].reshape(anchor_count, channels // anchor_count, grid_h, grid_w)
    stride_x, stride_y = input_width / grid_w, input_height / grid_h
    offset = (scale_x_y - 1.0) / 2.0
    columns = np.arange(grid_w, dtype=np.float32)[None, None, :]
    rows = np.arange(grid_h, dtype=np.float32)[None, :, None]
    anchors = np.asarray(anchors, dtype=np.float32)
    centre_x = (columns + _sigmoid(values[:, 0]) * scale_x_y - offset) * stride_x
    centre_y = (rows + _sigmoid(values[:, 1]) * scale_x_y - offset) * stride_y
    # Clip the exponent: an untrained or corrupted model must not overflow to inf.
    box_w = np.exp(np.minimum(values[:, 2], 20.0)) * anchors[:, 0, None, None]
    box_h = np.exp(np.minimum(values[:, 3], 20.0)) * anchors[:, 1, None, None]
    boxes = np.stack([centre_x - box_w / 2, centre_y - box_h / 2,
                      centre_x + box_w / 2, centre_y + box_h / 2], axis=-1).reshape(-1, 4)
    objectness = _sigmoid(values[:, 4]).reshape(-1)
    class_probs = _sigmoid(values[:, 5:]).transpose(0, 2, 3, 1).reshape(-1, channels //
                                                                        anchor_count - 5)
    return boxes, objectness, class_probs


def iou_matrix(a, b):
    """IoU of every box in a [N, 4] with every box in b [M, 4] (x1, y1, x2, y2)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    left = np.maximum(a[:, None, 0], b[None, :, 0])
    top = np.maximum(a[:, None, 1], b[None, :, 1])
    right = np.minimum(a[:, None, 2], b[None, :, 2])
    bottom = np.minimum(a[:, None, 3], b[None, :, 3])
    inter = np.clip(right - left, 0, None) * np.clip(bottom - top, 0, None)
    area_a = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1])
    area_b = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    return inter / np.maximum(area_a[:, None] + area_b[None, :] - inter, 1e-9)


def nms(boxes, scores, threshold):
    """Greedy NMS: indices of kept boxes, best score first."""
    order = np.argsort(-scores, kind='stable')
    keep = []
    while order.size:
        best = order[0]
        keep.append(int(best))
        if order.size == 1:
            break
        overlaps = iou_matrix(boxes[best], boxes[order[1:]])[0]
        order = order[1:][overlaps <= threshold]
    return keep


def class_aware_nms(boxes, scores, groups, threshold):
    """NMS within each group (class) only; indices kept, best score first."""
    keep = []
    for group in np.unique(groups):
        members = np.flatnonzero(groups == group)
        keep.extend(members[nms(boxes[members], scores[members], threshold)])
    return sorted(keep, key=lambda i: -scores[i])

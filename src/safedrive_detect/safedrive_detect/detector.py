# SPDX-License-Identifier: Apache-2.0
"""The detector core: RGB image -> KITTI-class boxes, with onnxruntime (no rclpy).

Pipeline per frame: letterbox into the network input (aspect kept, grey padding) ->
onnxruntime -> decode the YOLO heads -> keep boxes whose best needed class scores above
the threshold -> class-aware NMS -> merge riders with their bikes into Cyclist boxes.

Optional second pass (band_height_px > 0): the band of image rows around the horizon, at
the image's own resolution (no scaling), through the same session; far objects are a few
pixels tall there and vanish when the whole frame is scaled down. Its boxes join the
whole-frame ones before NMS. A band box that touches the band's top or bottom edge is an
object cut by the band (a near one): it is left to the whole-frame pass.
"""
from dataclasses import dataclass
import json
from pathlib import Path
import time

import numpy as np

from safedrive_detect.class_map import (default_class_map_path, find_riders, load_class_map,
                                        union_box)
from safedrive_detect.converter import HEADS_METADATA_KEY, INPUT_NAME
from safedrive_detect.yolo import class_aware_nms, decode_head_above, letterbox_geometry, nms

PAD_VALUE = 127  # letterbox padding, mid grey as in Darknet's letterbox
PRECISIONS = ('fp32', 'int8')
BAND_EDGE_PX = 2.0  # a band box this close to the band's top/bottom edge is cut by it


@dataclass
class DetectorConfig:
    model_path: str = ''        # ONNX from safedrive-darknet2onnx; '' = bundled YOLOv4-tiny
    names_path: str = ''        # one label per line; '' = the bundled coco.names
    class_map_path: str = ''    # '' = 1:1 for KITTI labels, else class_maps/coco_to_kitti.yaml
    # Network input [px], multiples of 32; KITTI's 1242x375 letterboxes into 640x192.
    # 832x256 costs 1.6x and was not better where it counts on drive 0052 (the lead car's
    # bottom 10 px high at 5 m); the band pass below adds the far objects (README).
    input_width: int = 640
    input_height: int = 192
    score_threshold: float = 0.25   # objectness * class probability
    nms_threshold: float = 0.45     # IoU above which the weaker box of a class is dropped
    # IoU above which the weaker of two boxes of *different* classes is dropped (YOLO often
    # calls one bus both "bus" and "train"); 1.0 keeps both.
    cross_class_nms_threshold: float = 0.7
    # onnxruntime intra-op threads. One: a second thread saves wall time but costs CPU the
    # graph's other processes need on a 2-core machine (see the README's bench table).
    threads: int = 1
    use_cuda: bool = True           # use the CUDA provider when onnxruntime offers it
    # Bundled model only (model_path ''): 'int8' = statically quantized (built into the
    # cache, calibrated at this input size), 'fp32' = as converted.
    precision: str = 'int8'
    # Second pass over the horizon band at native resolution: its height in image rows
    # (multiple of 32; 0 = off) and its centre row as a fraction of the image height.
    # 64 rows around KITTI's horizon (principal row 173-181 of 375) hold road contacts
    # beyond about 32 m at level pitch; cars beyond 50 m are under 25 px tall there.
    band_height_px: int = 64
    band_centre_fraction: float = 0.48
    # Its width in image columns (multiple of 32; 0 = the whole width), centred on the
    # column band_centre_x_fraction of the width: far objects sit near the vanishing point
    # (640 columns: +-22 m lateral at 50 m with KITTI's 721 px focal length).
    band_width_px: int = 640
    band_centre_x_fraction: float = 0.5


@dataclass
class Detection:
    class_name: str       # KITTI class
    model_label: str      # the model's label ('person+bicycle' for a merged rider)
    model_class_id: int   # index in the names file (of the person for a merged rider)
    score: float
    x1: float             # pixels in the original image
    y1: float
    x2: float
    y2: float


def validate_config(config):
    """Raise ValueError naming the field when the configuration cannot work."""
    for name in ('input_width', 'input_height'):
        value = getattr(config, name)
        if not isinstance(value, int) or value <= 0 or value % 32:
            raise ValueError(f'{name}={value!r}: expected a positive multiple of 32')
    for name in ('score_threshold', 'nms_threshold', 'cross_class_nms_threshold'):
        value = getattr(config, name)
        if not 0.0 <= value <= 1.0:
            raise ValueError(f'{name}={value!r}: expected a value in [0, 1]')
    if not isinstance(config.threads, int) or config.threads < 1:
        raise ValueError(f'threads={config.threads!r}: expected an integer >= 1')
    if config.precision not in PRECISIONS:
        raise ValueError(f'precision={config.precision!r}: expected one of {PRECISIONS}')
    band = config.band_height_px
    if not isinstance(band, int) or band < 0 or band % 32:
        raise ValueError(f'band_height_px={band!r}: expected 0 (off) or a positive '
                         'multiple of 32')
    band_width = config.band_width_px
    if not isinstance(band_width, int) or band_width < 0 or band_width % 32:
        raise ValueError(f'band_width_px={band_width!r}: expected 0 (whole width) or a '
                         'positive multiple of 32')
    for name in ('band_centre_fraction', 'band_centre_x_fraction'):
        if not 0.0 <= getattr(config, name) <= 1.0:
            raise ValueError(f'{name}={getattr(config, name)!r}: expected a value in [0, 1]')


def read_names(path):
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'{path}: names file not found (expected one label a line)')
    names = [line.strip() for line in path.read_text().splitlines() if line.strip()]
    if not names:
        raise ValueError(f'{path}: names file is empty (expected one label a line)')
    return names


class Detector:
    def __init__(self, config=None):
        import onnxruntime as ort

        self.config = config = config or DetectorConfig()
        validate_config(config)
        model_path, names_path = config.model_path, config.names_path
        if not model_path:
            from safedrive_detect.models import default_model_paths
            model_path = default_model_paths(
                config.precision, (config.input_width, config.input_height))[0]
        if not names_path:
            from safedrive_detect.models import bundled_darknet_files
            names_path = bundled_darknet_files()[2]
        if not Path(model_path).is_file():
            raise FileNotFoundError(f'model_path {model_path}: ONNX file not found')
        self.model_path, self.names_path = str(model_path), str(names_path)
        self.names = read_names(names_path)
        self.class_map = load_class_map(config.class_map_path
                                        or default_class_map_path(self.names), self.names)

        options = ort.SessionOptions()
        options.intra_op_num_threads = config.threads
        options.inter_op_num_threads = 1
        # onnxruntime's worker threads busy-wait for the next job by default. In a graph
        # of processes sharing two cores that spinning takes the CPU the other stages (and
        # the next frame's transport) need: measured here, 70 -> 41 ms CPU per frame.
        options.add_session_config_entry('session.intra_op.allow_spinning', '0')
        providers = ['CPUExecutionProvider']
        if config.use_cuda and 'CUDAExecutionProvider' in ort.get_available_providers():
            providers.insert(0, 'CUDAExecutionProvider')
        try:
            self.session = ort.InferenceSession(str(model_path), options, providers=providers)
        except Exception as error:  # onnxruntime raises its own exception types
            raise ValueError(f'model_path {model_path}: onnxruntime cannot load it: '
                             f'{error}') from None
        self.heads = self._read_heads(model_path)
        self._check_names(names_path)
        self._needed_ids = np.array(sorted(self.names.index(label)
                                           for label in self.class_map.needed_labels()))
        self._canvas = np.full((config.input_height, config.input_width, 3), PAD_VALUE,
                               np.uint8)
        self._blob = np.empty((1, 3, config.input_height, config.input_width), np.float32)
        self._band_blob = None
        self.last_timings_ms = {}

    def _read_heads(self, model_path):
        meta = self.session.get_modelmeta().custom_metadata_map
        if HEADS_METADATA_KEY not in meta:
            raise ValueError(f'model_path {model_path}: no {HEADS_METADATA_KEY!r} metadata; '
                             'convert Darknet models with safedrive-darknet2onnx')
        heads = json.loads(meta[HEADS_METADATA_KEY])
        outputs = [o.name for o in self.session.get_outputs()]
        if [h['name'] for h in heads] != outputs:
            raise ValueError(f'model_path {model_path}: outputs {outputs} do not match the '
                             f'heads in its metadata')
        return heads

    def _check_names(self, names_path):
        classes = {h['classes'] for h in self.heads}
        if classes != {len(self.names)}:
            raise ValueError(f'names_path {names_path}: {len(self.names)} labels, but the '
                             f'model has {sorted(classes)} classes')

    # The three stages are separate methods so the benchmark can time each.
    def preprocess(self, rgb):
        """Letterbox `rgb` into the input blob; returns the geometry to undo it."""
        import cv2

        _check_rgb(rgb)
        height, width = rgb.shape[:2]
        geometry = letterbox_geometry(width, height, self.config.input_width,
                                      self.config.input_height)
        _, new_w, new_h, left, top = geometry
        self._canvas[:] = PAD_VALUE
        self._canvas[top:top + new_h, left:left + new_w] = cv2.resize(
            np.ascontiguousarray(rgb), (new_w, new_h), interpolation=cv2.INTER_LINEAR)
        np.multiply(self._canvas.transpose(2, 0, 1), np.float32(1 / 255), out=self._blob[0])
        return geometry, (width, height)

    def band_window(self, width, height):
        """(first column, columns, first row, rows) of the horizon band in the image."""
        def span(size, wanted, fraction):
            count = min(wanted, size) if wanted else size
            return int(np.clip(round(fraction * size - count / 2), 0, size - count)), count
        config = self.config
        return (span(width, config.band_width_px, config.band_centre_x_fraction)
                + span(height, config.band_height_px, config.band_centre_fraction))

    def preprocess_band(self, rgb):
        """The band's pixels, unscaled, into a blob (padded to multiples of 32)."""
        height, width = rgb.shape[:2]
        window = left, columns, top, rows = self.band_window(width, height)
        shape = (1, 3, self.config.band_height_px, -(-columns // 32) * 32)
        if self._band_blob is None or self._band_blob.shape != shape:
            self._band_blob = np.full(shape, PAD_VALUE / 255, np.float32)
        np.multiply(rgb[top:top + rows, left:left + columns].transpose(2, 0, 1),
                    np.float32(1 / 255), out=self._band_blob[0, :, :rows, :columns])
        return window

    def infer(self, blob=None):
        return self.session.run(None, {INPUT_NAME: self._blob if blob is None else blob})

    def candidates(self, raw_outputs, geometry, image_size, input_size=None):
        """Boxes (image px), best score and class id of every box above the threshold."""
        input_width, input_height = input_size or (self.config.input_width,
                                                   self.config.input_height)
        boxes, scores = [], []
        for raw, head in zip(raw_outputs, self.heads):
            head_boxes, objectness, class_probs = decode_head_above(
                raw, head['anchors'], head['scale_x_y'], input_width, input_height,
                self.config.score_threshold, self._needed_ids)
            boxes.append(head_boxes)
            scores.append(objectness[:, None] * class_probs)
        boxes, scores = np.concatenate(boxes), np.concatenate(scores)
        if not len(scores):
            return boxes, np.zeros(0, np.float32), np.zeros(0, int)
        best = scores.argmax(axis=1)
        best_score = scores[np.arange(len(scores)), best]
        keep = best_score >= self.config.score_threshold
        boxes, best_score = boxes[keep], best_score[keep]
        scale, _, _, left, top = geometry
        width, height = image_size
        boxes = (boxes - np.array([left, top, left, top], np.float32)) / scale
        boxes = np.clip(boxes, 0, [width, height, width, height])
        return boxes, best_score, self._needed_ids[best[keep]]

    def band_candidates(self, raw_outputs, window, image_size):
        """Candidates of the band pass in image px, without the boxes the band cuts."""
        left, columns, top, rows = window
        width, height = image_size
        blob_height, blob_width = self._band_blob.shape[2:]
        boxes, scores, class_ids = self.candidates(
            raw_outputs, (1.0, 0, 0, -left, -top), image_size, (blob_width, blob_height))
        # A box reaching past a band edge that is not the image's edge belongs to an
        # object the band cuts (clipping to the image leaves the others alone).
        edge = BAND_EDGE_PX
        cut = np.zeros(len(boxes), bool)
        if top > 0:
            cut |= boxes[:, 1] <= top + edge
        if top + rows < height:
            cut |= boxes[:, 3] >= top + rows - edge
        if left > 0:
            cut |= boxes[:, 0] <= left + edge
        if left + columns < width:
            cut |= boxes[:, 2] >= left + columns - edge
        # Objects taller than half the band are near ones the whole-frame pass sees well;
        # a band box that tall is most often the part of one that the band holds.
        cut |= boxes[:, 3] - boxes[:, 1] > rows / 2
        return boxes[~cut], scores[~cut], class_ids[~cut]

    def postprocess(self, raw_outputs, geometry, image_size):
        return self.select(*self.candidates(raw_outputs, geometry, image_size))

    def select(self, boxes, scores, class_ids):
        """Class-aware NMS, cross-class NMS and the rider merge of the candidates.

        Both passes' boxes compete by score alone: preferring the band's native-resolution
        boxes let partial boxes of near objects win (measured: worse bottoms at 0-20 m).
        """
        config = self.config
        labels = [self.names[i] for i in class_ids]
        # Vehicles waiting for a rider get their own NMS group (they are no KITTI class).
        groups = np.array([self.class_map.kitti_by_label.get(label, '~' + label)
                           for label in labels])
        kept = class_aware_nms(boxes, scores, groups, config.nms_threshold) \
            if len(labels) else []
        if config.cross_class_nms_threshold < 1.0 and kept:
            kept = [kept[i] for i in nms(boxes[kept], scores[kept],
                                         config.cross_class_nms_threshold)]
        return self._assemble([(labels[i], int(class_ids[i]), float(scores[i]), boxes[i])
                               for i in kept])

    def _assemble(self, candidates):
        """Candidates (label, id, score, box) -> Detections, merging riders with bikes."""
        class_map = self.class_map
        riders = [i for i, c in enumerate(candidates) if c[0] in class_map.rider_labels]
        vehicles = [i for i, c in enumerate(candidates) if c[0] in class_map.vehicle_labels]
        pairs = find_riders([candidates[i][3] for i in riders],
                            [candidates[i][3] for i in vehicles], class_map.min_overlap)
        vehicle_of_rider = {riders[p]: candidates[vehicles[v]] for p, v in pairs}
        detections = []
        for index, (label, class_id, score, box) in enumerate(candidates):
            vehicle = vehicle_of_rider.get(index)
            if vehicle is not None:
                box = union_box(box, vehicle[3])
                detections.append(Detection(class_map.rider_class, f'{label}+{vehicle[0]}',
                                            class_id, score, *map(float, box)))
            elif label in class_map.kitti_by_label:
                detections.append(Detection(class_map.kitti_by_label[label], label, class_id,
                                            score, *map(float, box)))
        return detections

    def detect(self, rgb):
        """Detections in `rgb` (HxWx3 uint8); also fills last_timings_ms per stage."""
        clock = time.perf_counter
        start = clock()
        geometry, size = self.preprocess(rgb)
        prepared = clock()
        raw = self.infer()
        inferred = clock()
        preprocess_s, inference_s = prepared - start, inferred - prepared
        found = self.candidates(raw, geometry, size)
        if self.config.band_height_px:
            band_start = clock()
            band = self.preprocess_band(rgb)
            band_prepared = clock()
            band_raw = self.infer(self._band_blob)
            preprocess_s += band_prepared - band_start
            inference_s += clock() - band_prepared
            found = [np.concatenate(pair)
                     for pair in zip(found, self.band_candidates(band_raw, band, size))]
        detections = self.select(*found)
        total_s = clock() - start
        self.last_timings_ms = {'preprocess': 1e3 * preprocess_s,
                                'inference': 1e3 * inference_s,
                                'postprocess': 1e3 * (total_s - preprocess_s - inference_s)}
        return detections


def _check_rgb(rgb):
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f'expected an HxWx3 uint8 RGB image, got {rgb.shape} {rgb.dtype}')

# SPDX-License-Identifier: Apache-2.0
"""Model labels -> KITTI classes, and the person-on-a-bike -> Cyclist merge.

A class-map file is YAML (see class_maps/coco_to_kitti.yaml, documented in the README):
  classes: {model_label: KITTI class}      labels not listed are dropped
  riders:                                  optional
    rider_labels: [person]
    vehicle_labels: [bicycle, motorbike]
    class_name: Cyclist
    min_overlap: 0.3                       intersection / vehicle box area
"""
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from safedrive_common.kitti import KITTI_CLASSES

CLASS_MAP_DIR = Path(__file__).resolve().parent / 'class_maps'
COCO_CLASS_MAP = CLASS_MAP_DIR / 'coco_to_kitti.yaml'
KITTI_CLASS_MAP = CLASS_MAP_DIR / 'kitti_identity.yaml'
# Labels of KITTI-trained models that are not danger classes but still name KITTI data.
KITTI_EXTRA_LABELS = ('Person_sitting', 'DontCare')


class ClassMapError(ValueError):
    """A class-map file that is missing, malformed or fits no label of the model."""


@dataclass(frozen=True)
class ClassMap:
    kitti_by_label: dict
    rider_labels: frozenset = frozenset()
    vehicle_labels: frozenset = frozenset()
    rider_class: str = 'Cyclist'
    min_overlap: float = 0.3
    source: str = ''

    def needed_labels(self):
        """Labels the detector must keep: mapped ones and the vehicles riders sit on."""
        return set(self.kitti_by_label) | set(self.vehicle_labels)


def default_class_map_path(labels):
    """The 1:1 map for a model trained on KITTI names, the COCO map otherwise."""
    known = set(KITTI_CLASSES) | set(KITTI_EXTRA_LABELS)
    return KITTI_CLASS_MAP if labels and set(labels) <= known else COCO_CLASS_MAP


def load_class_map(path, labels):
    """Read and check a class map against the model's labels (names-file order)."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise ClassMapError(f'{path}: class-map file not found')
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as error:
        raise ClassMapError(f'{path}: not valid YAML: {error}') from None
    classes = data.get('classes')
    if not isinstance(classes, dict) or not classes:
        raise ClassMapError(f'{path}: expected a non-empty "classes:" mapping '
                            'of model label -> KITTI class')
    for label, kitti in classes.items():
        if kitti not in KITTI_CLASSES:
            raise ClassMapError(f'{path}: {label!r} maps to {kitti!r}; expected one of '
                                f'{", ".join(KITTI_CLASSES)}')
    riders = data.get('riders') or {}
    if not isinstance(riders, dict):
        raise ClassMapError(f'{path}: "riders:" must be a mapping')
    rider_class = riders.get('class_name', 'Cyclist')
    if rider_class not in KITTI_CLASSES:
        raise ClassMapError(f'{path}: riders.class_name {rider_class!r} is not a KITTI class')
    min_overlap = float(riders.get('min_overlap', 0.3))
    if not 0.0 < min_overlap <= 1.0:
        raise ClassMapError(f'{path}: riders.min_overlap {min_overlap} not in (0, 1]')
    label_set = set(labels)
    kitti_by_label = {str(k): v for k, v in classes.items() if str(k) in label_set}
    if not kitti_by_label:
        raise ClassMapError(f"{path}: maps none of the model's {len(labels)} labels "
                            f'(first ones: {", ".join(labels[:5])})')
    return ClassMap(
        kitti_by_label=kitti_by_label,
        rider_labels=frozenset(str(v) for v in riders.get('rider_labels', [])) & label_set,
        vehicle_labels=frozenset(str(v) for v in riders.get('vehicle_labels', [])) & label_set,
        rider_class=rider_class, min_overlap=min_overlap, source=str(path))


def _overlap_of_second(a, b):
    """Intersection area of boxes a and b divided by the area of b (x1, y1, x2, y2)."""
    width = min(a[2], b[2]) - max(a[0], b[0])
    height = min(a[3], b[3]) - max(a[1], b[1])
    area = max((b[2] - b[0]) * (b[3] - b[1]), 1e-9)
    return max(width, 0.0) * max(height, 0.0) / area


def find_riders(person_boxes, vehicle_boxes, min_overlap):
    """Pair persons with the vehicle under them: list of (person_index, vehicle_index).

    A vehicle is under a person when the person covers at least `min_overlap` of it, the
    person's centre is above the vehicle's and horizontally within it. Each vehicle and
    each person is used once; the best-covered pairs win.
    """
    candidates = []
    for p, person in enumerate(person_boxes):
        centre_x = 0.5 * (person[0] + person[2])
        centre_y = 0.5 * (person[1] + person[3])
        for v, vehicle in enumerate(vehicle_boxes):
            if not (vehicle[0] <= centre_x <= vehicle[2]) or \
                    centre_y >= 0.5 * (vehicle[1] + vehicle[3]):
                continue
            overlap = _overlap_of_second(person, vehicle)
            if overlap >= min_overlap:
                candidates.append((overlap, p, v))
    pairs, used_p, used_v = [], set(), set()
    for _, p, v in sorted(candidates, reverse=True):
        if p not in used_p and v not in used_v:
            pairs.append((p, v))
            used_p.add(p)
            used_v.add(v)
    return pairs


def union_box(a, b):
    return np.array([min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3])])

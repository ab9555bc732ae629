# SPDX-License-Identifier: Apache-2.0
"""Class maps: the shipped COCO and KITTI files, riders, and bad files."""
import numpy as np
import pytest
from safedrive_detect.class_map import (ClassMapError, COCO_CLASS_MAP, default_class_map_path,
                                        find_riders, KITTI_CLASS_MAP, load_class_map)
from safedrive_detect.detector import Detector, DetectorConfig, read_names
from safedrive_detect.models import bundled_darknet_files


@pytest.fixture(scope='module')
def coco_names():
    return read_names(bundled_darknet_files()[2])


def test_coco_map(coco_names):
    assert default_class_map_path(coco_names) == COCO_CLASS_MAP
    class_map = load_class_map(COCO_CLASS_MAP, coco_names)
    assert class_map.kitti_by_label == {'person': 'Pedestrian', 'car': 'Car', 'bus': 'Truck',
                                        'truck': 'Truck', 'train': 'Tram'}
    assert class_map.vehicle_labels == {'bicycle', 'motorbike'}
    assert 'dog' not in class_map.needed_labels()


def test_kitti_names_map_one_to_one():
    names = ['Car', 'Van', 'Truck', 'Pedestrian', 'Person_sitting', 'Cyclist', 'Tram', 'Misc']
    assert default_class_map_path(names) == KITTI_CLASS_MAP
    class_map = load_class_map(KITTI_CLASS_MAP, names)
    assert all(class_map.kitti_by_label[n] == n for n in names if n != 'Person_sitting')
    assert class_map.kitti_by_label['Person_sitting'] == 'Pedestrian'
    assert not class_map.vehicle_labels


def test_rider_pairs_need_the_person_above_the_bike():
    person = np.array([100, 50, 140, 150])
    bike_below = np.array([95, 110, 150, 170])
    bike_beside = np.array([300, 110, 350, 170])
    bike_above = np.array([95, 0, 150, 60])
    assert find_riders([person], [bike_beside, bike_below, bike_above], 0.3) == [(0, 1)]
    assert find_riders([person], [bike_beside], 0.3) == []


def test_detector_merges_rider_and_bike(coco_names):
    detector = Detector(DetectorConfig())
    person, bike, car = (coco_names.index(n) for n in ('person', 'bicycle', 'car'))
    candidates = [('person', person, 0.9, np.array([100., 50, 140, 150])),
                  ('bicycle', bike, 0.8, np.array([95., 110, 150, 170])),
                  ('bicycle', bike, 0.7, np.array([400., 110, 450, 170])),  # parked: dropped
                  ('car', car, 0.6, np.array([500., 100, 600, 160]))]
    detections = detector._assemble(candidates)
    assert [(d.class_name, d.model_label) for d in detections] == [
        ('Cyclist', 'person+bicycle'), ('Car', 'car')]
    assert (detections[0].x1, detections[0].y1, detections[0].x2, detections[0].y2) == (
        95, 50, 150, 170)


@pytest.mark.parametrize('text,message', [
    ('classes: {car: Automobile}', 'expected one of Car'),
    ('riders: {}', 'non-empty "classes:"'),
    ('classes: {dragon: Car}', 'maps none of'),
    ('classes: [car', 'not valid YAML'),
])
def test_bad_class_maps_are_named(tmp_path, coco_names, text, message):
    path = tmp_path / 'map.yaml'
    path.write_text(text)
    with pytest.raises(ClassMapError, match=message):
        load_class_map(path, coco_names)


def test_bad_detector_config_names_the_field():
    for field, value in (('input_width', 100), ('score_threshold', 1.5), ('threads', 0)):
        with pytest.raises(ValueError, match=field):
            Detector(DetectorConfig(**{field: value}))
    with pytest.raises(FileNotFoundError, match='model_path'):
        Detector(DetectorConfig(model_path='/nonexistent/model.onnx'))

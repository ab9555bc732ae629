# SPDX-License-Identifier: Apache-2.0
"""The camera's horizontal field of view on the road plane."""
import math

import numpy as np
import pytest
from safedrive_common.field_of_view import FieldOfView

# KITTI 2011_09_26 P_rect_02 and its 1242 px wide image; camera 1.65 m behind the bumper.
P = np.array([[721.5377, 0.0, 609.5593, 44.85728],
              [0.0, 721.5377, 172.854, 0.2163791],
              [0.0, 0.0, 1.0, 0.002745884]])


def kitti_view(**kwargs):
    return FieldOfView.from_projection(P, 1242, (-1.65, 0.0), **kwargs)


def test_bearings_of_the_image_edges():
    view = kitti_view()
    assert math.degrees(view.left_bearing_rad) == pytest.approx(40.19, abs=0.01)
    assert math.degrees(view.right_bearing_rad) == pytest.approx(-41.24, abs=0.01)


def test_points_in_and_out_of_view():
    view = kitti_view(max_range_m=80.0)
    x = np.array([20.0, 20.0, 20.0, 0.0, -5.0, 90.0])
    y = np.array([0.0, 17.0, -20.0, 3.0, 0.0, 0.0])
    # ahead; 38 deg left (in); 43 deg right (out); 61 deg left; behind; too far
    assert view.contains(x, y).tolist() == [True, True, False, False, False, False]
    # Half a car width beside the edge still counts when the margin allows it.
    edge_y = -(20.0 + 1.65) * math.tan(-view.right_bearing_rad) - 0.5
    assert not view.contains(20.0, edge_y)
    assert view.contains(20.0, edge_y, margin_m=0.8)


@pytest.mark.parametrize('P_bad, width', [(np.zeros((3, 4)), 1242), (P, 0)])
def test_bad_camera_is_an_error(P_bad, width):
    with pytest.raises(ValueError, match='expected'):
        FieldOfView.from_projection(P_bad, width, (-1.65, 0.0))

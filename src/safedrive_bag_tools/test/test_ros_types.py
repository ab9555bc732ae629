# SPDX-License-Identifier: Apache-2.0
"""Types outside the bag type store come from their installed interface package."""
import json
from pathlib import Path
import sys

import pytest
from safedrive_bag_tools.ros_types import ensure_type

# Installed with the Jazzy wheels, but newer than rosbags' own Jazzy type store.
NOT_IN_ROSBAGS = 'nav_msgs/msg/Goals'


def test_an_installed_type_is_registered_with_the_rosidl_hash():
    store = ensure_type(NOT_IN_ROSBAGS)
    assert NOT_IN_ROSBAGS in store.types
    generated = json.loads((Path(sys.prefix) / 'share' / 'nav_msgs' / 'msg'
                            / 'Goals.json').read_text())
    assert store.hash_rihs01(NOT_IN_ROSBAGS) == generated['type_hashes'][0]['hash_string']
    # and it serializes: a schema and CDR for the recorder
    msg = store.types[NOT_IN_ROSBAGS](
        header=store.types['std_msgs/msg/Header'](
            stamp=store.types['builtin_interfaces/msg/Time'](sec=1, nanosec=2),
            frame_id='map'), goals=[])
    assert store.deserialize_cdr(store.serialize_cdr(msg, NOT_IN_ROSBAGS),
                                 NOT_IN_ROSBAGS).header.frame_id == 'map'


def test_a_type_nobody_installed_is_a_lookup_error_naming_it():
    with pytest.raises(LookupError, match='nope_msgs/msg/Thing: no definition'):
        ensure_type('nope_msgs/msg/Thing')

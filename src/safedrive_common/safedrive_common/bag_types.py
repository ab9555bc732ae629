# SPDX-License-Identifier: Apache-2.0
"""A rosbags type store for Jazzy plus the safedrive_msgs definitions.

The safedrive types are registered from the same .msg files rosidl builds, found in the
installed package's share/ folder, so bags and the live graph can never disagree.
"""
from functools import lru_cache
from pathlib import Path
import sys

MSG_PACKAGE = 'safedrive_msgs'


def msg_directory():
    """Folder of the installed safedrive_msgs .msg files (falls back to the source tree)."""
    candidates = [Path(sys.prefix) / 'share' / MSG_PACKAGE / 'msg',
                  Path(__file__).resolve().parents[2] / MSG_PACKAGE / 'msg']
    for folder in candidates:
        if any(folder.glob('*.msg')):
            return folder
    raise FileNotFoundError(
        f'no {MSG_PACKAGE} .msg files in any of: {", ".join(map(str, candidates))}')


@lru_cache(maxsize=1)
def typestore():
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(msg_directory().glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'{MSG_PACKAGE}/msg/{path.stem}'))
    store.register(types)
    return store

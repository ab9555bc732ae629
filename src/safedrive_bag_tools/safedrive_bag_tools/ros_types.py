# SPDX-License-Identifier: Apache-2.0
"""Types of any installed ROS interface package in the bag type store (no rclpy).

The recorder must write each topic's schema into the MCAP file, so it needs the type's
definition, not only its Python class. Jazzy's standard types and safedrive_msgs are in
safedrive_common.bag_types.typestore(); anything else (a package of the user's, or
tf2_msgs built here) is read from its installed share/<package>/msg/<Name>.msg (or .idl),
with every type it uses, and registered once.
"""
from pathlib import Path
import re
import sys

from safedrive_common.bag_types import typestore

_TYPE_NAME = re.compile(r'^[A-Za-z]\w*/msg/[A-Za-z]\w*$')


def share_directories(package):
    """Candidate share/<package> folders: the ament index, then this environment."""
    folders = []
    try:
        from ament_index_python.packages import get_package_share_directory
        folders.append(Path(get_package_share_directory(package)))
    except (ImportError, LookupError, ValueError, OSError):   # OSError: no ament index
        pass
    folders.append(Path(sys.prefix) / 'share' / package)
    return folders


def _definition(msgtype):
    """{type: definition} of one type from its installed .msg or .idl file."""
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    package, _, name = msgtype.split('/')
    for folder in share_directories(package):
        msg, idl = folder / 'msg' / f'{name}.msg', folder / 'msg' / f'{name}.idl'
        if msg.is_file():
            return get_types_from_msg(msg.read_text(), msgtype)
        if idl.is_file():
            return get_types_from_idl(idl.read_text())
    raise LookupError(f'{msgtype}: no definition (msg/{name}.msg or .idl) in '
                      + ', '.join(str(f) for f in share_directories(package)))


def _referenced(value):
    """Every 'pkg/msg/Name' string nested in a rosbags field description."""
    if isinstance(value, str):
        return [value] if _TYPE_NAME.match(value) else []
    if isinstance(value, (tuple, list)):
        return [name for item in value for name in _referenced(item)]
    return []


def ensure_type(msgtype):
    """Register msgtype (and what it uses) in typestore(); LookupError when not installed."""
    store = typestore()
    pending, found = [msgtype], {}
    while pending:
        name = pending.pop()
        if name in store.types or name in found:
            continue
        for key, value in _definition(name).items():
            found[key] = value
            pending += [n for n in _referenced(value[1]) if n not in store.types]
    if found:
        store.register(found)
    return store

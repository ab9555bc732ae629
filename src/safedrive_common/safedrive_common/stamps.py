# SPDX-License-Identifier: Apache-2.0
"""builtin_interfaces/Time <-> seconds and nanoseconds."""


def stamp_to_ns(stamp):
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def stamp_to_sec(stamp):
    return stamp_to_ns(stamp) * 1e-9


def ns_to_stamp(ns, stamp=None):
    """Fill (or create) a builtin_interfaces/Time from integer nanoseconds."""
    if stamp is None:
        from builtin_interfaces.msg import Time
        stamp = Time()
    stamp.sec, stamp.nanosec = divmod(int(ns), 1_000_000_000)
    return stamp

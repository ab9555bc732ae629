# SPDX-License-Identifier: Apache-2.0
"""Haptic levels from the danger D (paper Table 3) and the zone / criterion codes.

The numbers are the constants of safedrive_msgs/Danger.msg and DangerObject.msg, repeated
here so the core needs no ROS; a test checks that both agree.
"""
import math

LEVEL_NONE = 0
LEVEL_1 = 1
LEVEL_2 = 2
LEVEL_3 = 3
LEVEL_EBA = 4   # emergency brake assist request

ZONE_DANGER = 0
ZONE_ATTENTION = 1
ZONE_SAFE = 2
ZONE_IGNORED = 3

CRITERION_NONE = 0
CRITERION_STOPPING_DISTANCE = 1
CRITERION_TIME_TO_COLLISION = 2
CRITERION_INTERSECTION = 3
CRITERION_DISTANCE = 4

MAX_DANGER = 10.0

# Lower bound of D for levels 1, 2, 3 and EBA (Table 3).
LEVEL_THRESHOLDS = (7.0, 8.0, 9.0, 10.0)


def haptic_level(danger):
    """Table 3: D in [7, 8) -> 1, [8, 9) -> 2, [9, 10) -> 3, D >= 10 -> EBA, else none."""
    if not math.isfinite(danger):
        return LEVEL_NONE
    level = LEVEL_NONE
    for index, threshold in enumerate(LEVEL_THRESHOLDS):
        if danger >= threshold:
            level = index + 1
    return level

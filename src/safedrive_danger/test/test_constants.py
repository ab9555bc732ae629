# SPDX-License-Identifier: Apache-2.0
"""The core's level, zone and criterion numbers are the message constants."""
from safedrive_danger import common, levels
from safedrive_msgs.msg import Danger, DangerObject, RangedObject, Track


def test_level_zone_and_criterion_constants_match_the_messages():
    for name in ('LEVEL_NONE', 'LEVEL_1', 'LEVEL_2', 'LEVEL_3', 'LEVEL_EBA'):
        assert getattr(levels, name) == getattr(Danger, name), name
    for name in ('ZONE_DANGER', 'ZONE_ATTENTION', 'ZONE_SAFE', 'ZONE_IGNORED',
                 'CRITERION_NONE', 'CRITERION_STOPPING_DISTANCE',
                 'CRITERION_TIME_TO_COLLISION', 'CRITERION_INTERSECTION',
                 'CRITERION_DISTANCE'):
        assert getattr(levels, name) == getattr(DangerObject, name), name


def test_track_state_and_ranging_statuses_match_the_messages():
    assert common.STATE_TENTATIVE == Track.STATE_TENTATIVE
    assert common.STATE_COASTING == Track.STATE_COASTING
    states = {state: common.from_track(Track(state=state)) for state in (
        Track.STATE_TENTATIVE, Track.STATE_CONFIRMED, Track.STATE_COASTING)}
    assert [(o.confirmed, o.measured) for o in states.values()] == [
        (False, True), (True, True), (True, False)]
    assert set(common.UNTRUSTED_STATUSES) == {
        RangedObject.STATUS_ABOVE_HORIZON, RangedObject.STATUS_BEYOND_MAX_RANGE,
        RangedObject.STATUS_INVALID_BOX}

# SPDX-License-Identifier: Apache-2.0
"""QoS profiles of the safedrive topics, in one place so publishers and subscribers agree."""
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

# Camera subscribers: sensor-data style, depth 1. A slow consumer drops stale frames
# instead of queueing them, so it always works on the newest image.
IMAGE_SUBSCRIBER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)

# Camera publishers (player, a live driver): reliable depth 1 is matched by best-effort
# and by reliable subscribers alike, and never queues more than the newest frame.
IMAGE_PUBLISHER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

# Per-frame results (detections, ranged objects, tracks, danger) and vehicle state:
# reliable and volatile; a late joiner gets no stale danger.
RESULT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

DANGER_QOS = RESULT_QOS

# camera_info and /vehicle/twist. Publishers (player) are reliable; subscribers accept
# best effort too, so they also match live drivers that publish with sensor-data QoS.
STATE_PUBLISHER_QOS = RESULT_QOS
STATE_SUBSCRIBER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)

# /eba/request is a state, not an edge: reliable + transient local depth 1 (a late
# subscriber gets the current state at once), republished every EBA_PERIOD_S by the
# haptics node, which offers a deadline of EBA_DEADLINE_S. A consumer requests a deadline
# of at least that (eba_request_qos()) and treats a missed deadline, or no publisher, as
# "the warning system is not working": no brake request can be trusted from it.
EBA_PERIOD_S = 0.1
EBA_DEADLINE_S = 0.3


def eba_request_qos(deadline_s=EBA_DEADLINE_S):
    """QoS of /eba/request, for the publisher (deadline it offers) and for consumers."""
    from rclpy.duration import Duration

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=1,
        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
        deadline=Duration(nanoseconds=int(deadline_s * 1e9)))

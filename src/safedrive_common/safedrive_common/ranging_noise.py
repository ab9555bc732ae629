# SPDX-License-Identifier: Apache-2.0
"""The least lateral error ranging reports, shared by ranging (which builds its sigmas with
it) and the tracker (which must not trust a lateral sigma below it)."""

# Lateral sigma floor [m] (the ranging parameter lateral_std_floor_m's default).
LATERAL_STD_FLOOR_M = 0.15
# Where on the near face a box's centre lies, as a share of the object's width [1].
FACE_WIDTH_SHARE = 0.2

# SPDX-License-Identifier: Apache-2.0
"""Visual ego-motion: forward speed, yaw rate and camera pitch from one camera."""

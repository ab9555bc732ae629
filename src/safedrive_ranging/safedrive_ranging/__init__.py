# SPDX-License-Identifier: Apache-2.0
"""Ground-plane ranging of detections from the camera matrix."""

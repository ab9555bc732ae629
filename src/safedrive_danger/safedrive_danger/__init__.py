# SPDX-License-Identifier: Apache-2.0
"""Danger evaluation D in [0, 10] per tracked object and haptic level."""

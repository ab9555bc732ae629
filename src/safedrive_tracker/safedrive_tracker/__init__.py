# SPDX-License-Identifier: Apache-2.0
"""Multi-object tracker on the ground plane with velocities."""

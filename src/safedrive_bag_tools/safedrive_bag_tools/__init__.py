# SPDX-License-Identifier: Apache-2.0
"""KITTI raw to MCAP converter, bag player and recorder."""

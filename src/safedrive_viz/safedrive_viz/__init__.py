# SPDX-License-Identifier: Apache-2.0
"""Overlays and 3D markers of the safedrive graph for Foxglove and RViz."""

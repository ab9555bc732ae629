"""Overlays and 3D markers of the safedrive graph for Foxglove and RViz."""

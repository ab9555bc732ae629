# SPDX-License-Identifier: Apache-2.0
"""Code shared by the safedrive packages: environment, QoS, images, bags, KITTI files."""

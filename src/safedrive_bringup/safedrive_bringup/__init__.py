# SPDX-License-Identifier: Apache-2.0
"""Launcher, graph configuration, demo report and benchmark of the safedrive graph."""

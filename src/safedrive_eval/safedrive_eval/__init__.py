# SPDX-License-Identifier: Apache-2.0
"""Evaluation and replay tools that chain several safedrive stages (no nodes here)."""

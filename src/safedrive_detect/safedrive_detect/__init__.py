# SPDX-License-Identifier: Apache-2.0
"""YOLO road-user detector on onnxruntime."""

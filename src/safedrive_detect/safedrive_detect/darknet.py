# SPDX-License-Identifier: Apache-2.0
"""Darknet .cfg and .weights readers (numpy only).

The .cfg is an INI-like list of [sections]; the first is [net], each later one is a layer
whose index (0-based, [net] not counted) is what `route`/`shortcut` refer to.
The .weights file is a small header followed by raw float32 arrays, one group per
convolutional layer in cfg order: biases, then (with batch norm) scales, rolling means and
rolling variances, then the kernel (filters x channels/groups x size x size).
"""
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


class DarknetFormatError(ValueError):
    """A .cfg or .weights file that cannot be read or does not fit its cfg."""


@dataclass
class Section:
    """One [section] of a cfg: its type, its options, and the cfg line it starts on."""

    kind: str
    options: dict = field(default_factory=dict)
    line: int = 0

    def get_int(self, key, default=None):
        return int(self._get(key, default))

    def get_float(self, key, default=None):
        return float(self._get(key, default))

    def get_str(self, key, default=None):
        return str(self._get(key, default))

    def get_ints(self, key, default=None):
        value = self._get(key, default)
        if isinstance(value, (list, tuple)):
            return [int(v) for v in value]
        return [int(v) for v in str(value).split(',') if v.strip()]

    def _get(self, key, default):
        if key in self.options:
            return self.options[key]
        if default is None:
            raise DarknetFormatError(f'[{self.kind}] at cfg line {self.line}: missing {key}=')
        return default


def parse_cfg(path):
    """Read a Darknet cfg into a list of Sections ([net] first)."""
    path = Path(path)
    if not path.is_file():
        raise DarknetFormatError(f'{path}: cfg file not found')
    sections = []
    for number, raw in enumerate(path.read_text().splitlines(), 1):
        line = raw.split('#', 1)[0].split(';', 1)[0].strip()
        if not line:
            continue
        if line.startswith('['):
            if not line.endswith(']'):
                raise DarknetFormatError(f'{path}:{number}: bad section header {raw!r}')
            sections.append(Section(line[1:-1].strip().lower(), {}, number))
            continue
        if '=' not in line or not sections:
            raise DarknetFormatError(f'{path}:{number}: expected key=value, got {raw!r}')
        key, _, value = line.partition('=')
        sections[-1].options[key.strip()] = value.strip()
    if not sections or sections[0].kind not in ('net', 'network'):
        raise DarknetFormatError(f'{path}: the first section must be [net]')
    return sections


class WeightsReader:
    """Sequential reader of a .weights file that names the layer when data runs out."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.is_file():
            raise DarknetFormatError(f'{self.path}: weights file not found')
        data = self.path.read_bytes()
        if len(data) < 16:
            raise DarknetFormatError(f'{self.path}: {len(data)} bytes; too short for a header')
        major, minor, revision = np.frombuffer(data, dtype='<i4', count=3)
        # Format 0.2+ stores the "images seen" counter as 64 bits, older ones as 32 bits.
        header_bytes = 20 if (major * 10 + minor) >= 2 else 16
        self.version = (int(major), int(minor), int(revision))
        payload = data[header_bytes:]
        if len(payload) % 4:
            raise DarknetFormatError(
                f'{self.path}: {len(payload)} bytes after the header is not a whole number '
                'of float32 values')
        self.values = np.frombuffer(payload, dtype='<f4')
        self.offset = 0

    def take(self, count, layer_name):
        left = self.values.size - self.offset
        if count > left:
            raise DarknetFormatError(
                f'{self.path}: truncated or mismatched at {layer_name}: it needs {count} more '
                f'float32 values but only {left} remain (read {self.offset} so far)')
        chunk = self.values[self.offset:self.offset + count]
        self.offset += count
        return chunk.astype(np.float32)

    def check_consumed(self):
        left = self.values.size - self.offset
        if left:
            raise DarknetFormatError(
                f'{self.path}: {left} float32 values left over after the last layer; these '
                'weights do not belong to this cfg (different filters, classes or layers)')

# SPDX-License-Identifier: Apache-2.0
"""The default models: built into the cache when missing, left alone when current."""
import json
import os
import subprocess
import sys

import onnx
from safedrive_detect.converter import CONVERTER_VERSION, VERSION_METADATA_KEY
from safedrive_detect.quantize import QUANTIZATION_METADATA_KEY


def _ensure(cache, *args):
    env = dict(os.environ, SAFEDRIVE_MODEL_CACHE=str(cache))
    done = subprocess.run([sys.executable, '-m', 'safedrive_detect.models', *args], env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_cache_is_filled_once_and_rebuilt_when_stale(tmp_path):
    cache = tmp_path / 'models'
    paths = _ensure(cache)
    model_path = cache / 'yolov4-tiny.onnx'
    assert paths['model_path'] == str(model_path)
    assert paths['names_path'].endswith('coco.names')
    props = {p.key: p.value for p in onnx.load(str(model_path)).metadata_props}
    assert props[VERSION_METADATA_KEY] == CONVERTER_VERSION
    first = model_path.stat().st_mtime_ns
    _ensure(cache)
    assert model_path.stat().st_mtime_ns == first      # current: not converted again
    model_path.write_bytes(b'half a file')
    _ensure(cache)
    assert model_path.stat().st_size > 20_000_000      # corrupt: rebuilt
    # fp32 and the INT8 model of the default input size; no partial files left.
    int8 = cache / 'yolov4-tiny-int8-640x192.onnx'    # the default input size
    assert paths['int8_model_paths'] == {'640x192': str(int8)}
    assert sorted(p.name for p in cache.iterdir()) == [int8.name, 'yolov4-tiny.onnx']


def test_int8_models_are_keyed_by_input_size(tmp_path):
    cache = tmp_path / 'models'
    paths = _ensure(cache, '--input-size', '640x192', '--input-size', '832x256')
    assert sorted(paths['int8_model_paths']) == ['640x192', '832x256']
    small = cache / 'yolov4-tiny-int8-640x192.onnx'
    first = small.stat().st_mtime_ns
    props = {p.key: p.value for p in onnx.load(str(cache / 'yolov4-tiny-int8-832x256.onnx'))
             .metadata_props}
    assert json.loads(props[QUANTIZATION_METADATA_KEY])['input_size'] == '832x256'
    assert props[VERSION_METADATA_KEY] == CONVERTER_VERSION   # fp32 metadata carried over
    _ensure(cache, '--input-size', '640x192')
    assert small.stat().st_mtime_ns == first              # current: not quantized again

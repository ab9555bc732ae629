# SPDX-License-Identifier: Apache-2.0
"""Darknet (cfg + weights) -> ONNX, for the YOLO layer types of yolov4 and yolov4-tiny.

The ONNX model:
- input `images`: float32 [batch, 3, height, width], RGB in [0, 1]; height and width are
  free (multiples of 32 for the YOLOv4 family);
- one output per [yolo] layer, `yolo0`, `yolo1`, ...: the raw (not yet activated) head
  tensor [batch, anchors * (5 + classes), grid_h, grid_w], Darknet's own layout;
- metadata `safedrive_yolo_heads` (JSON list, one entry per output: name, anchors in input
  pixels, classes, scale_x_y), which the detector needs to decode the heads.
Batch norm is folded into the convolution weights.

Command line: safedrive-darknet2onnx CFG WEIGHTS -o OUT.onnx
"""
import argparse
import json
import os
from pathlib import Path
import sys

import numpy as np

from safedrive_detect.darknet import DarknetFormatError, parse_cfg, WeightsReader

# Bumped whenever the graph the converter writes changes, so cached models get rebuilt.
CONVERTER_VERSION = '1'
OPSET = 13
HEADS_METADATA_KEY = 'safedrive_yolo_heads'
VERSION_METADATA_KEY = 'safedrive_converter_version'
INPUT_NAME = 'images'


class _Graph:
    """Collects ONNX nodes and initializers with readable unique names."""

    def __init__(self):
        from onnx import helper
        self.helper = helper
        self.nodes = []
        self.initializers = []

    def constant(self, name, array):
        from onnx import numpy_helper
        self.initializers.append(numpy_helper.from_array(np.asarray(array), name))
        return name

    def op(self, op_type, inputs, output, **attributes):
        self.nodes.append(self.helper.make_node(op_type, inputs, [output], name=output,
                                                **attributes))
        return output


def _activation(graph, name, tensor, activation, where):
    """Apply a Darknet activation; returns the output tensor name."""
    if activation == 'linear':
        return tensor
    if activation == 'leaky':
        return graph.op('LeakyRelu', [tensor], f'{name}_leaky', alpha=0.1)
    if activation == 'relu':
        return graph.op('Relu', [tensor], f'{name}_relu')
    if activation == 'logistic':
        return graph.op('Sigmoid', [tensor], f'{name}_logistic')
    if activation in ('mish', 'swish'):
        # mish(x) = x * tanh(softplus(x)); swish(x) = x * sigmoid(x). Built from basic ops
        # so the model runs on any opset >= 13 runtime.
        if activation == 'mish':
            soft = graph.op('Softplus', [tensor], f'{name}_softplus')
            gate = graph.op('Tanh', [soft], f'{name}_tanh')
        else:
            gate = graph.op('Sigmoid', [tensor], f'{name}_sigmoid')
        return graph.op('Mul', [tensor, gate], f'{name}_{activation}')
    raise DarknetFormatError(f'{where}: unsupported activation {activation!r} '
                             '(supported: linear, leaky, relu, logistic, mish, swish)')


def _convolutional(graph, section, name, tensor, channels, weights):
    filters = section.get_int('filters')
    size = section.get_int('size', 1)
    stride = section.get_int('stride', 1)
    groups = section.get_int('groups', 1)
    dilation = section.get_int('dilation', 1)
    padding = size // 2 if section.get_int('pad', 0) else section.get_int('padding', 0)
    batch_norm = section.get_int('batch_normalize', 0)
    if channels % groups:
        raise DarknetFormatError(f'{name}: {channels} input channels not divisible by '
                                 f'groups={groups}')
    kernel_count = filters * (channels // groups) * size * size
    # Darknet order: biases, [scales, rolling mean, rolling variance], kernel.
    bias = weights.take(filters, name)
    if batch_norm:
        scale = weights.take(filters, name)
        mean = weights.take(filters, name)
        variance = weights.take(filters, name)
    kernel = weights.take(kernel_count, name).reshape(filters, channels // groups, size, size)
    if batch_norm:
        # Darknet normalises with (x - mean) / (sqrt(var) + 1e-6), then scales and shifts.
        factor = scale / (np.sqrt(variance) + 1e-6)
        kernel = kernel * factor[:, None, None, None]
        bias = bias - mean * factor
    w = graph.constant(f'{name}_weight', kernel.astype(np.float32))
    b = graph.constant(f'{name}_bias', bias.astype(np.float32))
    out = graph.op('Conv', [tensor, w, b], f'{name}_conv', kernel_shape=[size, size],
                   strides=[stride, stride], pads=[padding] * 4, group=groups,
                   dilations=[dilation, dilation])
    out = _activation(graph, name, out, section.get_str('activation', 'logistic'), name)
    return out, filters, stride


def _maxpool(graph, section, name, tensor):
    stride = section.get_int('stride', 1)
    size = section.get_int('size', stride)
    # Darknet pads size-1 in total, the smaller half before: a 2x2/2 pool keeps even
    # sizes exact, a 5x5/1 pool (SPP) keeps the size.
    padding = section.get_int('padding', size - 1)
    before, after = padding // 2, padding - padding // 2
    for key in ('maxpool_depth', 'antialiasing'):
        if section.get_int(key, 0):
            raise DarknetFormatError(f'{name}: {key}=1 is not supported')
    out = graph.op('MaxPool', [tensor], f'{name}_maxpool', kernel_shape=[size, size],
                   strides=[stride, stride], pads=[before, before, after, after])
    return out, stride


def _upsample(graph, section, name, tensor):
    stride = section.get_int('stride', 2)
    if section.get_float('scale', 1.0) != 1.0:
        raise DarknetFormatError(f'{name}: scale != 1 is not supported')
    scales = graph.constant(f'{name}_scales', np.array([1, 1, stride, stride], np.float32))
    roi = graph.constant(f'{name}_roi', np.zeros(0, np.float32))
    out = graph.op('Resize', [tensor, roi, scales], f'{name}_upsample', mode='nearest',
                   coordinate_transformation_mode='asymmetric', nearest_mode='floor')
    return out, stride


def _absolute(index, current, name, count):
    layer = index + current if index < 0 else index
    if not 0 <= layer < current:
        raise DarknetFormatError(f'{name}: refers to layer {index} -> {layer}, which is not '
                                 f'an earlier layer (0..{current - 1})')
    return layer


def _route(graph, section, name, index, outputs):
    sources = [_absolute(i, index, name, len(outputs)) for i in section.get_ints('layers')]
    tensors = [outputs[s][0] for s in sources]
    channels = sum(outputs[s][1] for s in sources)
    strides = {outputs[s][2] for s in sources}
    if len(strides) > 1:
        raise DarknetFormatError(f'{name}: routes layers {sources} of different resolutions')
    if len(tensors) == 1:
        out = tensors[0]
    else:
        out = graph.op('Concat', tensors, f'{name}_concat', axis=1)
    groups = section.get_int('groups', 1)
    group_id = section.get_int('group_id', 0)
    if groups > 1:
        if channels % groups or not 0 <= group_id < groups:
            raise DarknetFormatError(f'{name}: cannot take group {group_id} of {groups} from '
                                     f'{channels} channels')
        width = channels // groups
        starts = graph.constant(f'{name}_starts', np.array([group_id * width], np.int64))
        ends = graph.constant(f'{name}_ends', np.array([(group_id + 1) * width], np.int64))
        axes = graph.constant(f'{name}_axes', np.array([1], np.int64))
        out = graph.op('Slice', [out, starts, ends, axes], f'{name}_group')
        channels = width
    return out, channels, strides.pop()


def _shortcut(graph, section, name, index, outputs, previous):
    sources = [_absolute(i, index, name, len(outputs)) for i in section.get_ints('from')]
    if section.get_str('weights_type', 'none') != 'none':
        raise DarknetFormatError(f'{name}: weighted shortcuts are not supported')
    out = previous[0]
    for source in sources:
        if outputs[source][1] != previous[1]:
            raise DarknetFormatError(f'{name}: adds layer {source} with {outputs[source][1]} '
                                     f'channels to {previous[1]} channels')
        out = graph.op('Add', [out, outputs[source][0]], f'{name}_add{source}')
    out = _activation(graph, name, out, section.get_str('activation', 'linear'), name)
    return out, previous[1], previous[2]


def _yolo_head(section, name, channels):
    mask = section.get_ints('mask')
    flat = section.get_ints('anchors')
    anchors = [flat[i:i + 2] for i in range(0, len(flat), 2)]
    classes = section.get_int('classes')
    if section.get_int('new_coords', 0):
        raise DarknetFormatError(f'{name}: new_coords=1 (scaled YOLOv4) is not supported')
    if any(not 0 <= m < len(anchors) for m in mask):
        raise DarknetFormatError(f'{name}: mask {mask} refers past the {len(anchors)} anchors')
    expected = len(mask) * (5 + classes)
    if channels != expected:
        raise DarknetFormatError(f'{name}: its input has {channels} channels; '
                                 f'{len(mask)} anchors x (5 + {classes} classes) = {expected}')
    return {'anchors': [anchors[m] for m in mask], 'classes': classes,
            'scale_x_y': section.get_float('scale_x_y', 1.0)}


def convert(cfg_path, weights_path):
    """Build the ONNX ModelProto of a Darknet network (raises DarknetFormatError)."""
    import onnx
    from onnx import helper, TensorProto

    sections = parse_cfg(cfg_path)
    net = sections[0]
    weights = WeightsReader(weights_path)
    graph = _Graph()
    # Each entry: (tensor name, channels, total stride from the input).
    outputs = []
    previous = (INPUT_NAME, net.get_int('channels', 3), 1)
    heads = []
    for index, section in enumerate(sections[1:]):
        name = f'layer{index}_{section.kind}'
        where = f'{name} (cfg line {section.line})'
        try:
            tensor, channels, stride = previous
            if section.kind == 'convolutional':
                tensor, channels, step = _convolutional(graph, section, name, tensor, channels,
                                                        weights)
                stride *= step
            elif section.kind == 'maxpool':
                tensor, step = _maxpool(graph, section, name, tensor)
                stride *= step
            elif section.kind == 'upsample':
                tensor, step = _upsample(graph, section, name, tensor)
                stride //= step
            elif section.kind == 'route':
                tensor, channels, stride = _route(graph, section, name, index, outputs)
            elif section.kind == 'shortcut':
                tensor, channels, stride = _shortcut(graph, section, name, index, outputs,
                                                     previous)
            elif section.kind == 'yolo':
                head = _yolo_head(section, name, channels)
                head.update(name=f'yolo{len(heads)}', stride=stride)
                heads.append(head)
                graph.op('Identity', [tensor], head['name'])
            elif section.kind == 'dropout':
                pass
            else:
                raise DarknetFormatError(f'unsupported layer type [{section.kind}]')
        except DarknetFormatError as error:
            message = str(error)
            raise DarknetFormatError(message if name in message else f'{where}: {message}')
        previous = (tensor, channels, stride)
        outputs.append(previous)
    weights.check_consumed()
    if not heads:
        raise DarknetFormatError(f'{cfg_path}: no [yolo] layer; nothing to output')

    dims = ['batch', net.get_int('channels', 3), 'height', 'width']
    inputs = [helper.make_tensor_value_info(INPUT_NAME, TensorProto.FLOAT, dims)]
    results = [helper.make_tensor_value_info(
        h['name'], TensorProto.FLOAT, ['batch', len(h['anchors']) * (5 + h['classes']),
                                       f'{h["name"]}_h', f'{h["name"]}_w']) for h in heads]
    model = helper.make_model(
        helper.make_graph(graph.nodes, Path(cfg_path).stem, inputs, results,
                          graph.initializers),
        opset_imports=[helper.make_opsetid('', OPSET)], producer_name='safedrive-darknet2onnx')
    metadata = {HEADS_METADATA_KEY: json.dumps(heads), VERSION_METADATA_KEY: CONVERTER_VERSION,
                'darknet_cfg': Path(cfg_path).name,
                'darknet_input_size': f'{net.get_int("width", 416)}x{net.get_int("height", 416)}'}
    helper.set_model_props(model, metadata)
    onnx.checker.check_model(model)
    return model


def convert_to_file(cfg_path, weights_path, out_path):
    """Convert and write atomically (a concurrent reader never sees half a file)."""
    import onnx
    model = convert(cfg_path, weights_path)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    partial = out_path.with_name(f'.{out_path.name}.{os.getpid()}.partial')
    onnx.save(model, str(partial))
    os.replace(partial, out_path)
    return out_path


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='safedrive-darknet2onnx',
        description='Convert a Darknet YOLO (v3/v4, tiny or full) cfg + weights to ONNX.')
    parser.add_argument('cfg', help='Darknet .cfg file')
    parser.add_argument('weights', help='Darknet .weights file')
    parser.add_argument('-o', '--output', required=True, help='ONNX file to write')
    args = parser.parse_args(argv)
    try:
        path = convert_to_file(args.cfg, args.weights, args.output)
    except DarknetFormatError as error:
        print(f'safedrive-darknet2onnx: {error}', file=sys.stderr)
        return 2
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())

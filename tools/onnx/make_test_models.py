#!/usr/bin/python3
"""Writes the small ONNX models the segmenter tests ship (tests/data/models/) with known weights.

Run with Debian's python3-onnx:  /usr/bin/python3 tools/onnx/make_test_models.py [OUT_DIR]

Every network takes a 1 x 3 x height x width float image (height and width symbolic) and is built from
hand-chosen constants, so a test can work out the mask of any pixel by hand:
  linear_logit        1x1 conv: logit = 1.0 c0 - 2.0 c1 + 0.5 c2 + 0.25       (c = normalised channels)
  half_res_logit      2x2 average pool (stride 2), then the same 1x1 conv: logits at half resolution
  argmax4             1x1 conv, four class scores: c0, c1, c2 and the constant 0.1
  two_channel         1x1 conv with two output channels (does not fit a 1-channel logit)
  flat_output         1x1 conv then Flatten: a 2-D output (fits no segmentation option)
The importer/ folder holds probes of OpenCV 4.6's ONNX importer (docs/segmenters.md reports which load):
Resize by scale factor and by size (computed from the input's shape, or constant), Clip in its opset-6 and
opset-11 forms, and a Shape -> Slice -> Concat -> Reshape round trip; the shape-dependent ones also with a
fixed input size (NAME_fixed.onnx).
"""

import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

LOGIT_WEIGHTS = [1.0, -2.0, 0.5]
LOGIT_BIAS = 0.25


def constant(name, values, dtype=np.float32):
    return numpy_helper.from_array(np.asarray(values, dtype=dtype), name)


# The fixed size the probes are also exported at, as a tracer with a fixed dummy input writes them.
PROBE_SIZE = (8, 12)


def image_input(fixed_size=None):
    height, width = fixed_size if fixed_size else ("height", "width")
    return helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, height, width])


def output(name, rank=4):
    shape = [1, None, None, None][:rank] if rank == 4 else [1, None]
    return helper.make_tensor_value_info(name, TensorProto.FLOAT, shape)


def conv_1x1(source, target, weights, bias, prefix):
    weights = np.asarray(weights, dtype=np.float32)
    out_channels = weights.shape[0]
    initialisers = [
        constant(prefix + "_w", weights.reshape(out_channels, 3, 1, 1)),
        constant(prefix + "_b", bias),
    ]
    node = helper.make_node("Conv", [source, prefix + "_w", prefix + "_b"], [target], kernel_shape=[1, 1])
    return [node], initialisers


def half_res_logit_nodes(target):
    pool = helper.make_node("AveragePool", ["image"], ["pooled"], kernel_shape=[2, 2], strides=[2, 2])
    nodes, initialisers = conv_1x1("pooled", target, [LOGIT_WEIGHTS], [LOGIT_BIAS], "logit")
    return [pool] + nodes, initialisers


def save(directory, name, nodes, initialisers, outputs, opset=11, fixed_size=None):
    graph = helper.make_graph(nodes, name, [image_input(fixed_size)], outputs, initialisers)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", opset)],
                              producer_name="maskslam make_test_models.py")
    onnx.checker.check_model(model)
    os.makedirs(directory, exist_ok=True)
    onnx.save(model, os.path.join(directory, name + ".onnx"))


def test_models(directory):
    nodes, inits = conv_1x1("image", "logit", [LOGIT_WEIGHTS], [LOGIT_BIAS], "logit")
    save(directory, "linear_logit", nodes, inits, [output("logit")])

    nodes, inits = half_res_logit_nodes("logit")
    save(directory, "half_res_logit", nodes, inits, [output("logit")])

    nodes, inits = conv_1x1("image", "scores", np.vstack([np.eye(3), np.zeros((1, 3))]), [0, 0, 0, 0.1], "scores")
    save(directory, "argmax4", nodes, inits, [output("scores")])

    nodes, inits = conv_1x1("image", "logits", [LOGIT_WEIGHTS, LOGIT_WEIGHTS], [0, 0], "logits")
    save(directory, "two_channel", nodes, inits, [output("logits")])

    nodes, inits = conv_1x1("image", "logit", [LOGIT_WEIGHTS], [LOGIT_BIAS], "logit")
    nodes.append(helper.make_node("Flatten", ["logit"], ["flat"], axis=1))
    save(directory, "flat_output", nodes, inits, [output("flat", rank=2)])


def importer_probes(directory):
    """Each shape-dependent probe is written twice: with symbolic height and width (NAME.onnx) and with the
    fixed PROBE_SIZE (NAME_fixed.onnx)."""

    def save_both(name, nodes, inits, outputs):
        save(directory, name, nodes, inits, outputs)
        save(directory, name + "_fixed", nodes, inits, outputs, fixed_size=PROBE_SIZE)

    # Resize by scale factor: roi and scales are constant inputs (opset 11 form).
    nodes, inits = half_res_logit_nodes("half")
    inits += [constant("roi", []), constant("scales", [1, 1, 2, 2])]
    nodes.append(helper.make_node("Resize", ["half", "roi", "scales"], ["logit"], mode="nearest"))
    save(directory, "resize_by_scale", nodes, inits, [output("logit")])

    # Resize to an explicit output size computed from the input's shape, as exporters write
    # F.interpolate(x, size=image.shape[2:]).
    nodes, inits = half_res_logit_nodes("half")
    inits += [constant("roi", []), constant("no_scales", []), constant("first", [0], np.int64),
              constant("spatial_from", [2], np.int64), constant("spatial_to", [4], np.int64)]
    nodes += [
        helper.make_node("Shape", ["image"], ["image_shape"]),
        helper.make_node("Shape", ["half"], ["half_shape"]),
        helper.make_node("Slice", ["half_shape", "first", "spatial_from"], ["batch_channels"]),
        helper.make_node("Slice", ["image_shape", "spatial_from", "spatial_to"], ["image_hw"]),
        helper.make_node("Concat", ["batch_channels", "image_hw"], ["sizes"], axis=0),
        helper.make_node("Resize", ["half", "roi", "no_scales", "sizes"], ["logit"], mode="nearest"),
    ]
    save_both("resize_by_size", nodes, inits, [output("logit")])

    # Resize to a constant output size.
    nodes, inits = half_res_logit_nodes("half")
    inits += [constant("roi", []), constant("no_scales", []), constant("sizes", [1, 1, *PROBE_SIZE], np.int64)]
    nodes.append(helper.make_node("Resize", ["half", "roi", "no_scales", "sizes"], ["logit"], mode="nearest"))
    save(directory, "resize_to_constant_size", nodes, inits, [output("logit")], fixed_size=PROBE_SIZE)

    # Clip with min and max as inputs (opset >= 11) and as attributes (opset 6).
    nodes, inits = conv_1x1("image", "raw", [LOGIT_WEIGHTS], [LOGIT_BIAS], "logit")
    inits += [constant("low", -1.0), constant("high", 1.0)]
    nodes.append(helper.make_node("Clip", ["raw", "low", "high"], ["logit"]))
    save(directory, "clip_opset11", nodes, inits, [output("logit")], opset=11)
    nodes, inits = conv_1x1("image", "raw", [LOGIT_WEIGHTS], [LOGIT_BIAS], "logit")
    nodes.append(helper.make_node("Clip", ["raw"], ["logit"], min=-1.0, max=1.0))
    save(directory, "clip_opset6", nodes, inits, [output("logit")], opset=6)

    # Flatten the spatial dims and restore them through Shape -> Gather -> Concat -> Reshape, as a traced
    # x.view(n, c, -1) ... x.view(n, c, h, w) exports.
    nodes, inits = conv_1x1("image", "raw", [LOGIT_WEIGHTS], [LOGIT_BIAS], "logit")
    inits += [constant("flat_shape", [1, 1, -1], np.int64), constant("first", [0], np.int64),
              constant("spatial_from", [2], np.int64), constant("spatial_to", [4], np.int64),
              constant("batch_channel", [1, 1], np.int64)]
    nodes += [
        helper.make_node("Reshape", ["raw", "flat_shape"], ["flat"]),
        helper.make_node("Shape", ["raw"], ["raw_shape"]),
        helper.make_node("Slice", ["raw_shape", "spatial_from", "spatial_to"], ["raw_hw"]),
        helper.make_node("Concat", ["batch_channel", "raw_hw"], ["full_shape"], axis=0),
        helper.make_node("Reshape", ["flat", "full_shape"], ["logit"]),
    ]
    save_both("shape_reshape", nodes, inits, [output("logit")])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    directory = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "..", "tests", "data", "models")
    test_models(directory)
    importer_probes(os.path.join(directory, "importer"))


if __name__ == "__main__":
    main()

"""ONNX export in the form OpenCV 4.6's importer reads, and the cv2.dnn side of the parity check.

OpenCV 4.6 rules kept here: static input shape (the size is baked in: no dynamic Shape/Gather/Reshape
chains), opset 11, up-sampling by a constant scale factor (Resize with scales, never sizes), no Clip
(ReLU only), constant folding so no training-only branches survive."""

import warnings

import cv2
import numpy as np
import onnx
import torch

OPSET = 11
INPUT_NAME = "image"
OUTPUT_NAME = "scores"


def drop_initialiser_identities(model):
    """A module used twice (ICNet's shared trunk) gets its folded weights copied through Identity nodes,
    which OpenCV 4.6 cannot import on constants; point their consumers at the weights themselves."""
    initialisers = {tensor.name for tensor in model.graph.initializer}
    aliases = {node.output[0]: node.input[0] for node in model.graph.node
               if node.op_type == "Identity" and node.input[0] in initialisers}
    kept = [node for node in model.graph.node if not (node.op_type == "Identity" and node.output[0] in aliases)]
    for node in kept:
        for i, name in enumerate(node.input):
            node.input[i] = aliases.get(name, name)
    del model.graph.node[:]
    model.graph.node.extend(kept)
    return model


def export(network, path, width, height):
    network.eval()
    dummy = torch.zeros(1, 3, height, width)
    with torch.no_grad(), warnings.catch_warnings():
        # The tracer warns where sizes become constants; constants are what OpenCV needs.
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        torch.onnx.export(network, dummy, path, opset_version=OPSET, input_names=[INPUT_NAME],
                          output_names=[OUTPUT_NAME], do_constant_folding=True)
    model = drop_initialiser_identities(onnx.load(path))
    onnx.checker.check_model(model)
    onnx.save(model, path)


def run_torch(network, inputs):
    network.eval()
    with torch.no_grad():
        return network(torch.from_numpy(inputs)).numpy()


def run_opencv(path, inputs, threads=1):
    """The same inputs (N x 3 x H x W float32, already normalised) through cv2.dnn, one image at a time
    as the C++ OnnxSegmenter runs them."""
    cv2.setNumThreads(threads)
    net = cv2.dnn.readNetFromONNX(path)
    outputs = []
    for image in inputs:
        net.setInput(np.ascontiguousarray(image[None]))
        outputs.append(net.forward())
    return np.concatenate(outputs)


# Parity criterion, elementwise: |cv2.dnn - torch| <= ABSOLUTE + RELATIVE |torch|. Confident logits reach
# |x| ~ 100, where float32 carries only ~1e-5 absolute and the two libraries' different summation orders
# differ by ~1e-4; near the decision threshold (|x| < 1) the bound is 1e-4 to 2e-4 absolute.
ABSOLUTE_TOLERANCE = 1e-4
RELATIVE_TOLERANCE = 1e-4


def parity(reference, exported):
    """(max |difference|, max of |difference| / (ABSOLUTE + RELATIVE |reference|), which must be <= 1)."""
    difference = np.abs(exported - reference)
    bound = ABSOLUTE_TOLERANCE + RELATIVE_TOLERANCE * np.abs(reference)
    return float(difference.max()), float((difference / bound).max())


def max_difference(network, path, inputs):
    return parity(run_torch(network, inputs), run_opencv(path, inputs))

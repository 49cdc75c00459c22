#!/usr/bin/env python3
# A tiny detector in ONNX, for the plumbing of the detector service's ONNX backend: a 64x64 input,
# YOLOv8's output layout [1, 4 + C, N] with C = 2 classes and N = 3 candidates (box centre, width,
# height in input pixels, then the class scores). Candidate 0's class 0 scores the image's mean
# brightness (so the test can tell the frame really reached the model); candidate 1 scores class 1
# at 0.2 (under a 0.3 threshold); candidate 2 scores class 1 at 0.9 at the top-left corner. Built of
# operators Debian's OpenCV 4.6 runs: GlobalAveragePool, Flatten, Gemm, Reshape.
#   /usr/bin/python3 make_tiny_onnx.py OUT.onnx      (Debian: python3-onnx)
import sys, numpy as np, onnx
from onnx import helper, TensorProto, numpy_helper
H, W, C, N = 64, 64, 2, 3
X = helper.make_tensor_value_info('images', TensorProto.FLOAT, [1, 3, H, W])
Y = helper.make_tensor_value_info('output0', TensorProto.FLOAT, [1, 4 + C, N])
bias = np.zeros((4 + C, N), np.float32)
bias[:4, 0] = [32, 24, 16, 32]
bias[:4, 1] = [32, 24, 16, 32]; bias[5, 1] = 0.2
bias[:4, 2] = [8, 8, 8, 8]; bias[5, 2] = 0.9
weight = np.zeros(((4 + C) * N, 3), np.float32)
weight[4 * N + 0, :] = 1.0 / 3  # class 0 of candidate 0: the mean of the three channel means
nodes = [
  helper.make_node('GlobalAveragePool', ['images'], ['gap']),
  helper.make_node('Flatten', ['gap'], ['flat'], axis=1),
  helper.make_node('Gemm', ['flat', 'weight', 'bias'], ['lin'], transB=1),
  helper.make_node('Reshape', ['lin', 'shape'], ['output0']),
]
inits = [numpy_helper.from_array(weight, 'weight'), numpy_helper.from_array(bias.reshape(-1), 'bias'),
         numpy_helper.from_array(np.array([1, 4 + C, N], np.int64), 'shape')]
g = helper.make_graph(nodes, 'tiny', [X], [Y], inits)
m = helper.make_model(g, opset_imports=[helper.make_opsetid('', 13)])
onnx.checker.check_model(m)
onnx.save(m, sys.argv[1])

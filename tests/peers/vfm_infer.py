"""onnxruntime-Python on the same model and input tensor as radio_features: the reference for its features
and its speed.

    vfm_infer.py MODEL.onnx INPUT.f32 N C H W THREADS OUT.f32 [REPEAT]

Reads the input tensor (raw little-endian float32, shape N C H W), runs the model's first output on the
CPU provider with THREADS intra-op threads, writes the output as raw float32 and prints a JSON line with its
shape and, when REPEAT > 0, the time of each of REPEAT further runs [ms].
"""
import json
import sys
import time

import numpy as np
import onnxruntime as ort

model, inp, out = sys.argv[1], sys.argv[2], sys.argv[8]
shape = [int(v) for v in sys.argv[3:7]]
threads = int(sys.argv[7])
repeat = int(sys.argv[9]) if len(sys.argv) > 9 else 0
options = ort.SessionOptions()
options.intra_op_num_threads = threads
options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
session = ort.InferenceSession(model, options, providers=["CPUExecutionProvider"])
x = np.fromfile(inp, "<f4").reshape(shape)
feed = {session.get_inputs()[0].name: x}
y = session.run(None, feed)[0]
times = []
for _ in range(repeat):
    t = time.perf_counter()
    session.run(None, feed)
    times.append((time.perf_counter() - t) * 1e3)
np.ascontiguousarray(y, "<f4").tofile(out)
print(json.dumps({"shape": list(y.shape), "ms": times}))

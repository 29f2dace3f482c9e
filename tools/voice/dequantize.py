"""Moonshine base-en with its weights dequantized once, for ONNX Runtime.

The moonshine-cpp wheel's .ort models keep every weight as int8 with a
scale and a zero point, and turn each back into float32 (Cast, Mul, Add)
on every run: for the decoder that is all 33 M weights once per token,
about three quarters of a token's time. ONNX Runtime does not fold
constants in .ort models, so this does it once: the .ort model saved as
ONNX (unoptimised), each Cast-Mul-Add chain on initializers replaced by its
float32 value (the same float32 arithmetic, so the same weights), and the
If node's branches named (ONNX requires it; the .ort has none).

Usage: dequantize.py SRC.ort DST.onnx
"""
import os
import sys

import numpy as np
import onnx
import onnxruntime as ort
from onnx import numpy_helper


def ort_to_onnx(src, dst):
    so = ort.SessionOptions()
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_DISABLE_ALL
    so.optimized_model_filepath = dst
    ort.InferenceSession(src, so, providers=["CPUExecutionProvider"])


def name_branches(graph, prefix):
    for node in graph.node:
        for a in node.attribute:
            if a.type == onnx.AttributeProto.GRAPH:
                if not a.g.name:
                    a.g.name = f"{prefix}/{node.name}/{a.name}"
                name_branches(a.g, a.g.name)


def dequantize(graph):
    """Replaces each `Add(Mul(Cast(q), scale), zero_point)` of initializers
    by its value; returns how many."""
    inits = {i.name: i for i in graph.initializer}
    made_by = {o: n for n in graph.node for o in n.output}
    values, nodes, used = {}, set(), set()
    for add in graph.node:
        if add.op_type != "Add":
            continue
        mul = made_by.get(add.input[0])
        cast = made_by.get(mul.input[0]) if mul is not None else None
        if mul is None or cast is None or mul.op_type != "Mul" or cast.op_type != "Cast":
            continue
        q, scale, zero = cast.input[0], mul.input[1], add.input[1]
        if not all(n in inits for n in (q, scale, zero)):
            continue
        arr = lambda n: numpy_helper.to_array(inits[n]).astype(np.float32)
        values[add.output[0]] = arr(q) * arr(scale) + arr(zero)
        nodes |= {cast.name, mul.name, add.name}
        used |= {q, scale, zero}
    kept = [n for n in graph.node if n.name not in nodes]
    del graph.node[:]
    graph.node.extend(kept)
    kept = [i for i in graph.initializer if i.name not in used]
    del graph.initializer[:]
    graph.initializer.extend(kept)
    for name, v in values.items():
        graph.initializer.append(numpy_helper.from_array(v, name))
    return len(values)


def main(src, dst):
    raw = dst + ".raw"
    ort_to_onnx(src, raw)
    model = onnx.load(raw)
    os.remove(raw)
    name_branches(model.graph, "main")
    n = dequantize(model.graph)
    onnx.save(model, dst + ".part")
    os.rename(dst + ".part", dst)
    print(f"{os.path.basename(src)}: {n} weights dequantized -> {dst}", file=sys.stderr)


if __name__ == "__main__":
    main(*sys.argv[1:3])

"""The fixes OpenCV 4.6's ONNX importer needs, applied to a converted model.

OpenCV 4.6 reads Clip only in its pre-opset-11 form (one input, `min` and
`max` attributes); tf2onnx writes opset 11's (min and max as constant
inputs), which it refuses ("node_proto.input_size() == 1"). Each such Clip
(the landmark model's Relu6) is rewritten to the attribute form. Only the
`.dnn.onnx` copy is changed: ONNX Runtime runs the original.

usage: python dnn_fixes.py IN.onnx OUT.onnx
"""
import sys

import onnx
from onnx import helper, numpy_helper


def constant_values(graph):
    values = {t.name: numpy_helper.to_array(t) for t in graph.initializer}
    for node in graph.node:
        if node.op_type == "Constant":
            for a in node.attribute:
                if a.name == "value":
                    values[node.output[0]] = numpy_helper.to_array(a.t)
    return values


def fix_clips(graph):
    values = constant_values(graph)
    fixed = 0
    for i, node in enumerate(graph.node):
        if node.op_type != "Clip" or len(node.input) == 1:
            continue
        bounds = {}
        for name, key in zip(node.input[1:], ("min", "max")):
            if name:
                if name not in values:
                    raise SystemExit(f"{node.name}: {key} is not a constant")
                bounds[key] = float(values[name].reshape(-1)[0])
        new = helper.make_node("Clip", [node.input[0]], list(node.output), name=node.name, **bounds)
        graph.node.remove(node)
        graph.node.insert(i, new)
        fixed += 1
    return fixed


def fix_gemms(graph):
    inits = {t.name: t for t in graph.initializer}
    fixed = 0
    for node in graph.node:
        if node.op_type != "Gemm" or node.input[1] not in inits:
            continue
        attrs = {a.name: helper.get_attribute_value(a) for a in node.attribute}
        if attrs.get("transB", 0) != 0 or attrs.get("transA", 0) != 0:
            continue
        w = numpy_helper.to_array(inits[node.input[1]])
        name = node.input[1] + "_transposed"
        graph.initializer.append(numpy_helper.from_array(w.T.copy(), name))
        node.input[1] = name
        for a in list(node.attribute):
            if a.name == "transB":
                node.attribute.remove(a)
        node.attribute.append(helper.make_attribute("transB", 1))
        fixed += 1
    return fixed


def main():
    src, dst = sys.argv[1:3]
    model = onnx.load(src)
    clips = fix_clips(model.graph)
    gemms = fix_gemms(model.graph)
    onnx.save(model, dst)
    print(f"dnn_fixes: {src}: {clips} Clip and {gemms} Gemm node(s) rewritten", file=sys.stderr)


if __name__ == "__main__":
    main()

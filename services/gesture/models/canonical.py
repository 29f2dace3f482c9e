"""Makes a tf2onnx output byte-stable, so its sha256 can be checked.

tf2onnx names the tensors its optimizer folds from a counter whose value
differs from run to run (the same graph comes out as const_fold_opt__703
once and const_fold_opt__641 the next). This renames every tensor and node
that is not a graph input or output by its place in the graph (node order
is stable), orders the initializers by first use and drops the doc string
(it records the input path).

usage: python canonical.py IN.onnx OUT.onnx
"""
import sys

import onnx


def canonicalize(model):
    g = model.graph
    keep = {v.name for v in g.input} | {v.name for v in g.output}
    names = {}

    def rename(old, new):
        if old and old not in keep and old not in names:
            names[old] = new

    order = {}
    for i, node in enumerate(g.node):
        for j, name in enumerate(node.input):
            rename(name, f"c{i}_{j}")
            order.setdefault(name, (i, j))
        for j, name in enumerate(node.output):
            rename(name, f"t{i}_{j}")
    for i, node in enumerate(g.node):
        node.name = f"n{i}_{node.op_type}"
        node.doc_string = ""
        node.input[:] = [names.get(n, n) for n in node.input]
        node.output[:] = [names.get(n, n) for n in node.output]
    inits = sorted(g.initializer, key=lambda t: order.get(t.name, (len(g.node), 0)))
    for t in inits:
        t.name = names.get(t.name, t.name)
    del g.initializer[:]
    g.initializer.extend(inits)
    for v in g.value_info:
        v.name = names.get(v.name, v.name)
    g.doc_string = ""
    model.doc_string = ""


def main():
    src, dst = sys.argv[1:3]
    model = onnx.load(src)
    canonicalize(model)
    onnx.checker.check_model(model)
    onnx.save(model, dst)


if __name__ == "__main__":
    main()

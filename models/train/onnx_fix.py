"""Small ONNX graph edits for the exported demo model."""
from __future__ import annotations

import numpy as np
import onnx
from onnx import numpy_helper


def _attr(node: onnx.NodeProto, name: str, default=None):
    for a in node.attribute:
        if a.name == name:
            return onnx.helper.get_attribute_value(a)
    return default


def _const_value(graph: onnx.GraphProto, name: str, depth: int = 0):
    """The value of `name` if it is computed from constants only (numpy evaluation).

    torch 1.13 exports F.pad's pads as a small Concat/Reshape/Slice/Transpose/Cast chain
    over constants that its constant folding leaves alone; this evaluates such chains.
    """
    for init in graph.initializer:
        if init.name == name:
            return numpy_helper.to_array(init)
    node = next((n for n in graph.node if name in n.output), None)
    if node is None or depth > 16:
        return None
    if node.op_type == "Constant":
        return numpy_helper.to_array(node.attribute[0].t)
    ins = [_const_value(graph, i, depth + 1) if i else None for i in node.input]
    if any(v is None for v, i in zip(ins, node.input) if i):
        return None
    op = node.op_type
    if op == "ConstantOfShape":
        t = _attr(node, "value")
        fill = numpy_helper.to_array(t) if t is not None else np.zeros(1, np.float32)
        return np.full(tuple(int(v) for v in ins[0]), fill.reshape(-1)[0], dtype=fill.dtype)
    if op == "Concat":
        return np.concatenate(ins, axis=_attr(node, "axis"))
    if op == "Reshape":
        return ins[0].reshape(tuple(int(v) for v in ins[1]))
    if op == "Transpose":
        return np.transpose(ins[0], _attr(node, "perm"))
    if op == "Cast":
        return ins[0].astype(onnx.mapping.TENSOR_TYPE_TO_NP_TYPE[_attr(node, "to")])
    if op == "Slice":
        data, starts, ends = ins[0], ins[1], ins[2]
        axes = ins[3] if len(ins) > 3 and ins[3] is not None else range(len(starts))
        steps = ins[4] if len(ins) > 4 and ins[4] is not None else [1] * len(starts)
        sl = [slice(None)] * data.ndim
        for s_, e_, a_, st_ in zip(starts, ends, axes, steps):
            sl[int(a_)] = slice(int(s_), int(max(min(e_, 2**62), -2**62)), int(st_))
        return data[tuple(sl)]
    return None


def remove_dead_nodes(model: onnx.ModelProto) -> None:
    g = model.graph
    live = {o.name for o in g.output}
    keep = []
    for node in reversed(list(g.node)):
        if any(o in live for o in node.output):
            keep.append(node)
            live.update(i for i in node.input if i)
    keep.reverse()
    del g.node[:]
    g.node.extend(keep)


def fold_pads_into_convs(model: onnx.ModelProto) -> int:
    """Pad(constant 0, spatial only) -> Conv becomes one Conv with asymmetric `pads`.

    TF's SAME padding for stride-2 convs pads only bottom/right; torch can only express
    that with F.pad, which exports as a separate Pad node. ONNX Conv takes per-side pads.
    """
    g = model.graph
    consumers: dict[str, list] = {}
    for node in g.node:
        for i in node.input:
            consumers.setdefault(i, []).append(node)
    folded, drop = 0, []
    for node in g.node:
        if node.op_type != "Pad":
            continue
        mode = next((a.s for a in node.attribute if a.name == "mode"), b"constant")
        if mode != b"constant" or len(node.input) < 2:
            continue
        pads = _const_value(g, node.input[1])
        value = _const_value(g, node.input[2]) if len(node.input) > 2 and node.input[2] else np.zeros(1)
        users = consumers.get(node.output[0], [])
        if pads is None or value is None or np.any(value != 0) or len(users) != 1 or users[0].op_type != "Conv":
            continue
        pads = [int(v) for v in pads]  # [n0, c0, h0, w0, n1, c1, h1, w1]
        if pads[0] or pads[1] or pads[4] or pads[5] or min(pads) < 0:
            continue
        conv = users[0]
        old = next((a for a in conv.attribute if a.name == "pads"), None)
        base = list(old.ints) if old is not None else [0, 0, 0, 0]
        new = [base[0] + pads[2], base[1] + pads[3], base[2] + pads[6], base[3] + pads[7]]
        if old is not None:
            conv.attribute.remove(old)
        conv.attribute.append(onnx.helper.make_attribute("pads", new))
        conv.input[0] = node.input[0]
        drop.append(node)
        folded += 1
    for node in drop:
        g.node.remove(node)
    remove_dead_nodes(model)
    return folded


def set_metadata(model: onnx.ModelProto, kv: dict[str, str]) -> None:
    for k, v in kv.items():
        for p in model.metadata_props:
            if p.key == k:
                p.value = v
                break
        else:
            model.metadata_props.append(onnx.StringStringEntryProto(key=k, value=v))

"""Minimal reader for TFLite flatbuffers: just enough of the schema to walk a graph.

TFLite files are FlatBuffers with the schema in tensorflow/lite/schema/schema.fbs.
Instead of generated code we read the few tables we need by field index:
Model{1: operator_codes, 2: subgraphs, 4: buffers}, SubGraph{0: tensors, 1: inputs,
2: outputs, 3: operators}, Tensor{0: shape, 1: type, 2: buffer, 3: name},
Operator{0: opcode_index, 1: inputs, 2: outputs, 4: builtin_options},
OperatorCode{0: deprecated_builtin_code, 3: builtin_code}, Buffer{0: data}.
Builtin options tables are returned raw; callers read the fields they know.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field

import numpy as np

# BuiltinOperator values (schema.fbs) for the ops a MobileNet-SSD uses.
BUILTIN_NAMES = {0: "ADD", 2: "CONCATENATION", 3: "CONV_2D", 4: "DEPTHWISE_CONV_2D", 6: "DEQUANTIZE",
                 14: "LOGISTIC", 22: "RESHAPE", 32: "CUSTOM", 17: "MAX_POOL_2D", 1: "AVERAGE_POOL_2D",
                 19: "RELU", 21: "RELU6", 25: "SOFTMAX", 40: "MEAN", 18: "MUL"}
# TensorType values -> numpy dtypes.
TENSOR_TYPES = {0: np.float32, 1: np.float16, 2: np.int32, 3: np.uint8, 4: np.int64, 9: np.int8}
ACTIVATIONS = {0: None, 1: "relu", 3: "relu6"}


class Table:
    """A FlatBuffers table at absolute position `pos` in `buf`."""

    def __init__(self, buf: bytes, pos: int):
        self.buf, self.pos = buf, pos
        vt = pos - struct.unpack_from("<i", buf, pos)[0]
        self.vt_len = struct.unpack_from("<H", buf, vt)[0]
        self.vt = vt

    def _off(self, idx: int) -> int:
        o = 4 + 2 * idx
        if o >= self.vt_len:
            return 0
        return struct.unpack_from("<H", self.buf, self.vt + o)[0]

    def scalar(self, idx: int, fmt: str, default=0):
        o = self._off(idx)
        return default if o == 0 else struct.unpack_from("<" + fmt, self.buf, self.pos + o)[0]

    def _indirect(self, idx: int) -> int | None:
        o = self._off(idx)
        if o == 0:
            return None
        p = self.pos + o
        return p + struct.unpack_from("<I", self.buf, p)[0]

    def table(self, idx: int) -> "Table | None":
        p = self._indirect(idx)
        return None if p is None else Table(self.buf, p)

    def vector_raw(self, idx: int) -> tuple[int, int] | None:
        """(start, length) of a vector field's elements."""
        p = self._indirect(idx)
        if p is None:
            return None
        return p + 4, struct.unpack_from("<I", self.buf, p)[0]

    def vector(self, idx: int, fmt: str) -> list:
        v = self.vector_raw(idx)
        if v is None:
            return []
        start, n = v
        return list(struct.unpack_from(f"<{n}{fmt}", self.buf, start))

    def tables(self, idx: int) -> list["Table"]:
        v = self.vector_raw(idx)
        if v is None:
            return []
        start, n = v
        return [Table(self.buf, start + 4 * i + struct.unpack_from("<I", self.buf, start + 4 * i)[0])
                for i in range(n)]

    def string(self, idx: int) -> str:
        v = self.vector_raw(idx)
        if v is None:
            return ""
        start, n = v
        return self.buf[start:start + n].decode("utf-8", "replace")

    def bytes_(self, idx: int) -> bytes:
        v = self.vector_raw(idx)
        if v is None:
            return b""
        start, n = v
        return self.buf[start:start + n]


@dataclass
class TensorInfo:
    name: str
    shape: list[int]
    dtype: type
    data: np.ndarray | None  # constant data, or None for activations


@dataclass
class OpInfo:
    op: str
    inputs: list[int]
    outputs: list[int]
    options: Table | None
    index: int = 0
    extra: dict = field(default_factory=dict)


def load(buf: bytes) -> tuple[list[TensorInfo], list[OpInfo], list[int], list[int]]:
    """Tensors, operators (in execution order), graph inputs and outputs of subgraph 0."""
    if buf[4:8] != b"TFL3":
        raise ValueError("not a TFLite flatbuffer (file identifier is %r, want b'TFL3')" % buf[4:8])
    model = Table(buf, struct.unpack_from("<I", buf, 0)[0])
    codes = []
    for oc in model.tables(1):
        # builtin_code (field 3) supersedes the deprecated int8 field 0 from schema v3a on.
        codes.append(max(oc.scalar(0, "b"), oc.scalar(3, "i")))
    buffers = [b.bytes_(0) for b in model.tables(4)]
    sub = model.tables(2)[0]
    tensors = []
    for t in sub.tables(0):
        shape = t.vector(0, "i")
        dtype = TENSOR_TYPES.get(t.scalar(1, "b"), None)
        data = buffers[t.scalar(2, "I")] if t.scalar(2, "I") < len(buffers) else b""
        arr = None
        if data and dtype is not None:
            arr = np.frombuffer(data, dtype=dtype).reshape(shape).copy()
        tensors.append(TensorInfo(t.string(3), shape, dtype, arr))
    ops = []
    for i, o in enumerate(sub.tables(3)):
        code = codes[o.scalar(0, "I")]
        ops.append(OpInfo(BUILTIN_NAMES.get(code, f"OP{code}"), o.vector(1, "i"), o.vector(2, "i"),
                          o.table(4), i))
    return tensors, ops, sub.vector(1, "i"), sub.vector(2, "i")


def conv_options(op: OpInfo) -> dict:
    """Padding/stride/activation of CONV_2D and DEPTHWISE_CONV_2D (schema field order differs)."""
    t = op.options
    if op.op == "CONV_2D":
        act_idx, dil = 3, (4, 5)
    elif op.op == "DEPTHWISE_CONV_2D":
        act_idx, dil = 4, (5, 6)
    else:
        raise ValueError(op.op)
    return {"padding": "SAME" if t.scalar(0, "b") == 0 else "VALID",
            "stride": (t.scalar(2, "i", 1), t.scalar(1, "i", 1)),
            "activation": ACTIVATIONS[t.scalar(act_idx, "b")],
            "dilation": (t.scalar(dil[1], "i", 1), t.scalar(dil[0], "i", 1)),
            "depth_multiplier": t.scalar(3, "i", 1) if op.op == "DEPTHWISE_CONV_2D" else 1}

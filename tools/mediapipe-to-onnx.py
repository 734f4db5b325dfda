#!/usr/bin/env python3
"""Convert MediaPipe's face detector and face mesh (TFLite) to the ONNX files
mien embeds (dev-only; mien itself never runs Python).

    pip install tflite onnx numpy ai-edge-litert    # ai-edge-litert: the check
    pip download mediapipe==0.10.21 --no-deps -d /tmp/mp
    python3 tools/mediapipe-to-onnx.py /tmp/mp/mediapipe-0.10.21-*.whl models/

It writes models/face_detection_short_range.onnx and models/face_landmark.onnx,
copies the wheel's LICENSE and face_mesh_connections.py beside them, and
checks every converted model against the TFLite interpreter on random and
structured inputs, failing if any output differs by more than 1e-4
(relative to the output's range).

What the conversion changes (also in models/PROVENANCE.md):
- the graphs run channels-first (NCHW): the input is [1, 3, H, W] instead of
  TFLite's [1, H, W, 3]; outputs keep TFLite's shapes and names;
- float16 weights behind DEQUANTIZE nodes stay float16 constants (rten
  widens them to float32 when it loads the model, exactly as DEQUANTIZE does);
- fused activations become separate Relu nodes; SAME padding becomes explicit
  pads. Nothing is retrained, pruned or re-quantised.

The graphs use ten TFLite ops (CONV_2D, DEPTHWISE_CONV_2D, ADD, RELU, PRELU,
PAD, MAX_POOL_2D, RESHAPE, CONCATENATION, DEQUANTIZE); any other op stops the
script with its name.
"""
import hashlib
import sys
import zipfile
from pathlib import Path

import numpy as np
import onnx
import tflite
from onnx import TensorProto, helper, numpy_helper
from tflite.BuiltinOperator import BuiltinOperator
from tflite.BuiltinOptions import BuiltinOptions

WHEEL_MODELS = {
    "face_detection_short_range": "mediapipe/modules/face_detection/face_detection_short_range.tflite",
    "face_landmark": "mediapipe/modules/face_landmark/face_landmark.tflite",
}
WHEEL_EXTRAS = {
    "LICENSE": "mediapipe-0.10.21.dist-info/LICENSE",
    "face_mesh_connections.py": "mediapipe/python/solutions/face_mesh_connections.py",
}
OP_NAMES = {v: k for k, v in BuiltinOperator.__dict__.items() if not k.startswith("_")}
DTYPES = {0: np.float32, 1: np.float16, 2: np.int32, 4: np.int64}
# NHWC axis -> NCHW axis
AXIS = {0: 0, 1: 2, 2: 3, 3: 1, -1: 1}


def options(op, cls):
    o = cls()
    t = op.BuiltinOptions()
    o.Init(t.Bytes, t.Pos)
    return o


class Converter:
    def __init__(self, data):
        self.model = tflite.Model.GetRootAsModel(data, 0)
        self.g = self.model.Subgraphs(0)
        self.nodes, self.inits, self.consts = [], [], {}
        self.uid = 0
        for i in range(self.g.TensorsLength()):
            t = self.g.Tensors(i)
            buf = self.model.Buffers(t.Buffer())
            if buf is not None and buf.DataLength() > 0:
                arr = np.frombuffer(buf.DataAsNumpy().tobytes(), dtype=DTYPES[t.Type()])
                self.consts[i] = arr.reshape(t.ShapeAsNumpy()) if t.ShapeLength() else arr

    def name(self, i):
        return self.g.Tensors(i).Name().decode()

    def shape(self, i):
        return [int(d) for d in self.g.Tensors(i).ShapeAsNumpy()]

    def fresh(self, base):
        self.uid += 1
        return f"{base}__{self.uid}"

    def const(self, arr, base):
        n = self.fresh(base)
        self.inits.append(numpy_helper.from_array(np.ascontiguousarray(arr), n))
        return n

    def node(self, op, ins, out, **attrs):
        self.nodes.append(helper.make_node(op, ins, [out], name=self.fresh(op), **attrs))
        return out

    def activation(self, act, x, out):
        # tflite ActivationFunctionType: 0 none, 1 relu, 3 relu6
        if act == 0:
            return self.node("Identity", [x], out)
        if act == 1:
            return self.node("Relu", [x], out)
        raise SystemExit(f"unsupported fused activation {act}")

    @staticmethod
    def same_pads(size, k, stride, dil, padding):
        if padding == 1:  # VALID
            return 0, 0
        out = -(-size // stride)
        total = max((out - 1) * stride + (k - 1) * dil + 1 - size, 0)
        return total // 2, total - total // 2

    def conv(self, op, ins, out, depthwise):
        x, w = ins[0], self.consts[ins[1]]
        b = self.consts[ins[2]] if len(ins) > 2 and ins[2] >= 0 else None
        cls = tflite.DepthwiseConv2DOptions if depthwise else tflite.Conv2DOptions
        o = options(op, cls)
        _, h, wd, c = self.shape(x)
        if depthwise:
            w = w.transpose(3, 0, 1, 2)  # [1,KH,KW,C*M] -> [C*M,1,KH,KW]
            group = c
        else:
            w = w.transpose(0, 3, 1, 2)  # [O,KH,KW,I] -> [O,I,KH,KW]
            group = 1
        kh, kw = w.shape[2], w.shape[3]
        dh, dw = o.DilationHFactor(), o.DilationWFactor()
        pt, pb = self.same_pads(h, kh, o.StrideH(), dh, o.Padding())
        pl, pr = self.same_pads(wd, kw, o.StrideW(), dw, o.Padding())
        cins = [self.env[x], self.const(w, "w")] + ([self.const(b, "b")] if b is not None else [])
        y = self.node("Conv", cins, self.fresh("conv"), kernel_shape=[kh, kw],
                      strides=[o.StrideH(), o.StrideW()], dilations=[dh, dw],
                      pads=[pt, pl, pb, pr], group=group)
        self.activation(o.FusedActivationFunction(), y, out)

    def convert(self, graph_name):
        g = self.g
        self.env = {}
        inputs = []
        for k in range(g.InputsLength()):
            i = g.Inputs(k)
            n, c, h, w = [self.shape(i)[d] for d in (0, 3, 1, 2)]
            self.env[i] = self.name(i)
            inputs.append(helper.make_tensor_value_info(self.name(i), TensorProto.FLOAT, [n, c, h, w]))
        layout = {i: "nchw" for i in self.env}
        for k in range(g.OperatorsLength()):
            op = g.Operators(k)
            code = self.model.OperatorCodes(op.OpcodeIndex())
            opname = OP_NAMES.get(max(code.BuiltinCode(), code.DeprecatedBuiltinCode()))
            ins = [op.Inputs(j) for j in range(op.InputsLength())]
            o = op.Outputs(0)
            out = self.name(o)
            if opname == "DEQUANTIZE":
                # Kept as stored (float16): rten widens FLOAT16 constants to
                # float32 when it loads them, exactly.
                self.consts[o] = self.consts[ins[0]]
                continue
            layout[o] = "nchw" if len(self.shape(o)) == 4 else "plain"
            self.env[o] = out
            if opname == "CONV_2D":
                self.conv(op, ins, out, False)
            elif opname == "DEPTHWISE_CONV_2D":
                self.conv(op, ins, out, True)
            elif opname == "RELU":
                self.node("Relu", [self.env[ins[0]]], out)
            elif opname == "PRELU":
                alpha = self.consts[ins[1]]
                alpha = alpha.reshape(-1, 1, 1)  # per channel, NCHW broadcast
                self.node("PRelu", [self.env[ins[0]], self.const(alpha, "alpha")], out)
            elif opname == "ADD":
                a = options(op, tflite.AddOptions)
                y = self.node("Add", [self.env[ins[0]], self.env[ins[1]]], self.fresh("add"))
                self.activation(a.FusedActivationFunction(), y, out)
            elif opname == "PAD":
                p = self.consts[ins[1]].astype(np.int64)  # [[n],[h],[w],[c]] x (begin,end)
                order = [0, 3, 1, 2]
                pads = [p[d][0] for d in order] + [p[d][1] for d in order]
                self.node("Pad", [self.env[ins[0]], self.const(np.array(pads, np.int64), "pads")],
                          out, mode="constant")
            elif opname == "MAX_POOL_2D":
                a = options(op, tflite.Pool2DOptions)
                _, h, w, _ = self.shape(ins[0])
                kh, kw = a.FilterHeight(), a.FilterWidth()
                pt, pb = self.same_pads(h, kh, a.StrideH(), 1, a.Padding())
                pl, pr = self.same_pads(w, kw, a.StrideW(), 1, a.Padding())
                y = self.node("MaxPool", [self.env[ins[0]]], self.fresh("pool"), kernel_shape=[kh, kw],
                              strides=[a.StrideH(), a.StrideW()], pads=[pt, pl, pb, pr])
                self.activation(a.FusedActivationFunction(), y, out)
            elif opname == "RESHAPE":
                x = self.env[ins[0]]
                if layout[ins[0]] == "nchw":
                    x = self.node("Transpose", [x], self.fresh("nhwc"), perm=[0, 2, 3, 1])
                shape = np.array(self.shape(o), np.int64)
                self.node("Reshape", [x, self.const(shape, "shape")], out)
            elif opname == "CONCATENATION":
                a = options(op, tflite.ConcatenationOptions)
                axis = a.Axis()
                if layout[ins[0]] == "nchw":
                    axis = AXIS[axis]
                y = self.node("Concat", [self.env[i] for i in ins], self.fresh("concat"), axis=axis)
                self.activation(a.FusedActivationFunction(), y, out)
            else:
                raise SystemExit(f"{graph_name}: unsupported TFLite op {opname}")
        outputs = []
        for k in range(g.OutputsLength()):
            i = g.Outputs(k)
            shape = self.shape(i)
            final = self.name(i) + "__out"
            if layout[i] == "nchw":
                self.node("Transpose", [self.env[i]], final, perm=[0, 2, 3, 1])
            else:
                self.node("Identity", [self.env[i]], final)
            # Keep TFLite's output names.
            self.nodes[-1].output[0] = self.name(i)
            for nd in self.nodes[:-1]:
                nd.output[:] = [self.name(i) + "__pre" if x == self.name(i) else x for x in nd.output]
                nd.input[:] = [self.name(i) + "__pre" if x == self.name(i) else x for x in nd.input]
            self.nodes[-1].input[0] = self.name(i) + "__pre"
            outputs.append(helper.make_tensor_value_info(self.name(i), TensorProto.FLOAT, shape))
        graph = helper.make_graph(self.nodes, graph_name, inputs, outputs, self.inits)
        m = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)],
                              producer_name="mien tools/mediapipe-to-onnx.py")
        m.ir_version = 8
        onnx.checker.check_model(m)
        return m


def widened(onnx_model):
    """The model with its float16 constants widened to float32, as rten
    loads it (onnxruntime takes no mixed-precision Conv)."""
    m = onnx.ModelProto()
    m.CopyFrom(onnx_model)
    for i, t in enumerate(m.graph.initializer):
        if t.data_type == TensorProto.FLOAT16:
            m.graph.initializer[i].CopyFrom(numpy_helper.from_array(numpy_helper.to_array(t).astype(np.float32), t.name))
    return m


def check(tflite_bytes, onnx_model, name):
    """Worst output difference against the TFLite interpreter, relative to range."""
    onnx_model = widened(onnx_model)
    from ai_edge_litert.interpreter import Interpreter
    import onnxruntime as ort
    it = Interpreter(model_content=tflite_bytes)
    it.allocate_tensors()
    inp = it.get_input_details()[0]
    outs = it.get_output_details()
    sess = ort.InferenceSession(onnx_model.SerializeToString())
    rng = np.random.default_rng(1)
    _, h, w, _ = inp["shape"]
    yy, xx = np.mgrid[0:h, 0:w] / max(h, w)
    cases = [rng.uniform(-1, 1, (1, h, w, 3)), rng.uniform(0, 1, (1, h, w, 3)),
             np.stack([np.sin(9 * xx), np.cos(7 * yy), xx * yy], -1)[None]]
    worst = 0.0
    for x in cases:
        x = x.astype(np.float32)
        it.set_tensor(inp["index"], x)
        it.invoke()
        got = sess.run(None, {sess.get_inputs()[0].name: x.transpose(0, 3, 1, 2)})
        for d, g in zip(outs, got):
            ref = it.get_tensor(d["index"])
            assert ref.shape == g.shape, (name, ref.shape, g.shape)
            scale = max(float(np.abs(ref).max()), 1.0)
            worst = max(worst, float(np.abs(ref - g).max()) / scale)
    print(f"{name}: worst difference against TFLite {worst:.2e} (relative to output range)")
    if worst > 1e-4:
        raise SystemExit(f"{name}: conversion differs from TFLite by {worst:.2e} > 1e-4")


def main():
    wheel, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(wheel) as z:
        for dest, member in WHEEL_EXTRAS.items():
            (out / dest).write_bytes(z.read(member))
        for name, member in WHEEL_MODELS.items():
            data = z.read(member)
            print(f"{member}: sha256 {hashlib.sha256(data).hexdigest()}")
            m = Converter(data).convert(name)
            check(data, m, name)
            path = out / f"{name}.onnx"
            path.write_bytes(m.SerializeToString())
            print(f"{path}: {path.stat().st_size} bytes, sha256 "
                  f"{hashlib.sha256(path.read_bytes()).hexdigest()}")


if __name__ == "__main__":
    main()

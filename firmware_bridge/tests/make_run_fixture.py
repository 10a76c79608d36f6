#!/usr/bin/env python3
"""Writes a deterministic `synet run` scenario: a model, frames and a robot.yaml.

The model is a known function, not a trained network, so the test judges the
pipeline and the CAN link, not a model's accuracy: a 1x1 convolution gives each
pixel the features (G, R), and the config's prototype (1, 0) scores it by cosine
G / |(G, R)|. Green-grey ground scores about 0.86 (free), the red box about 0.15
(blocked). The box waits at the left edge, outside the corridor, and moves into
the middle of the corridor at one frame; this script prints that frame's
sequence number (`synet run` counts frames from 1 in file order).

usage: make_run_fixture.py OUT_DIR [--frames N] [--obstacle-from K] [--size WxH] [--budget-ms MS]
                           [--camera-timeout-ms MS]
Needs python3-onnx (Debian's /usr/bin/python3).
"""
import argparse
import os

import onnx
from onnx import TensorProto, helper


def write_model(path, w, h):
    weight = helper.make_tensor('w', TensorProto.FLOAT, [2, 3, 1, 1], [0, 1, 0, 1, 0, 0])  # (G, R)
    node = helper.make_node('Conv', ['image', 'w'], ['features'], kernel_shape=[1, 1])
    graph = helper.make_graph([node], 'color_features',
                              [helper.make_tensor_value_info('image', TensorProto.FLOAT, [1, 3, h, w])],
                              [helper.make_tensor_value_info('features', TensorProto.FLOAT, [1, 2, h, w])],
                              [weight])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid('', 13)], producer_name='make_run_fixture')
    for k, v in (('preprocess.channels', 'RGB'), ('preprocess.scale', '0.00392156863'),
                 ('preprocess.mean', '0,0,0'), ('preprocess.std', '1,1,1')):
        model.metadata_props.add(key=k, value=v)
    onnx.checker.check_model(model)
    onnx.save(model, path)


def write_frame(path, w, h, box_x0):
    """Ground with a fixed texture; a red box 12x12 px at box_x0 in the lower half."""
    rows = []
    for y in range(h):
        row = bytearray()
        for x in range(w):
            t = (x * 7 + y * 13) % 11  # texture, so the frames are not flat colour
            r, g, b = 85 + t, 145 + t, 75 + t
            if box_x0 is not None and box_x0 <= x < box_x0 + 12 and h - 18 <= y < h - 6:
                r, g, b = 200, 30, 30
            row += bytes((r, g, b))
        rows.append(bytes(row))
    with open(path, 'wb') as f:
        f.write(b'P6 %d %d 255\n' % (w, h))
        f.write(b''.join(rows))


CONFIG = """%%YAML:1.0
# make_run_fixture.py: image-space grid, corridor in the middle 40 %% of the
# lower half. The frame budget is generous: the CAN tests run on an emulated
# CPU (qemu TCG), which stalls for a few hundred ms now and then, and a
# deadline STOP there would hide the obstacle STOP under test.
model_id: 7
heartbeat_hz: 20
safety: {frame_budget_ms: %(budget)g, camera_timeout_ms: %(camera_timeout)g, healthy_frames: 3}
grid: {rows: 6, cols: 8}
corridor: {image_col_lo: 0.3, image_col_hi: 0.7, image_rows_from_bottom: 0.5}
prototype: [1, 0]
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('out')
    ap.add_argument('--frames', type=int, default=40)
    ap.add_argument('--obstacle-from', type=int, default=21, help='sequence number (1-based) of the first frame with the box in the corridor')
    ap.add_argument('--size', default='64x48')
    ap.add_argument('--budget-ms', type=float, default=250)
    ap.add_argument('--camera-timeout-ms', type=float, default=2000)
    a = ap.parse_args()
    w, h = (int(v) for v in a.size.split('x'))
    frames = os.path.join(a.out, 'frames')
    os.makedirs(frames, exist_ok=True)
    write_model(os.path.join(a.out, 'color_features.onnx'), w, h)
    with open(os.path.join(a.out, 'robot.yaml'), 'w') as f:
        f.write(CONFIG % {'budget': a.budget_ms, 'camera_timeout': a.camera_timeout_ms})
    for seq in range(1, a.frames + 1):
        box = 0 if seq < a.obstacle_from else (w - 12) // 2
        write_frame(os.path.join(frames, 'f%04d.ppm' % seq), w, h, box)
    print('first_obstacle_seq=%d' % a.obstacle_from)


if __name__ == '__main__':
    main()

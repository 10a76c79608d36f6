#!/usr/bin/python3
"""Generate ONNX's backend node tests (model.onnx + test_data_set_*/{input,output}_*.pb).

    /usr/bin/python3 scripts/gen_onnx_node_tests.py -o BUILD/onnx_node_data

Debian ships onnx without its generated test data, so we run onnx's own generator.
onnx 1.12's test cases still use np.float/np.int/np.bool/np.object, which numpy 1.24
removed; they are restored as the builtins they aliased before the generator runs.

The result is cached: DIR/.complete records the onnx version it was made with, and a
matching stamp skips the work. Generation goes to a sibling temp dir first so an
interrupted run never leaves a half-filled DIR that looks complete.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
import warnings

import numpy as np


def restore_numpy_aliases() -> None:
    for name, alias in (("float", float), ("int", int), ("bool", bool), ("object", object),
                        ("complex", complex), ("str", str)):
        if name not in np.__dict__:
            setattr(np, name, alias)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args()

    restore_numpy_aliases()
    import onnx
    from onnx.backend.test import cmd_tools

    out = os.path.abspath(args.output)
    stamp = os.path.join(out, ".complete")
    want = f"onnx {onnx.__version__}\n"
    if not args.force and os.path.exists(stamp):
        with open(stamp) as f:
            if f.read() == want:
                print(f"{out}: up to date ({want.strip()})")
                return 0

    tmp = out + ".tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sys.argv = ["cmd_tools", "generate-data", "-o", tmp]
        cmd_tools.main()
    with open(os.path.join(tmp, ".complete"), "w") as f:
        f.write(want)
    shutil.rmtree(out, ignore_errors=True)
    os.replace(tmp, out)
    n = len(os.listdir(os.path.join(out, "node")))
    print(f"{out}: {n} node tests generated in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

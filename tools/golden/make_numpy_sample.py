#!/usr/bin/env python3
"""Writes tests/fixtures/numpy_sample.safetensors with numpy alone (no safetensors package), so
that tests/nn/test_safetensors.cpp reads a file that clps did not write: F32 and F64 tensors, a
0-d tensor, an empty tensor and string metadata, laid out as the safetensors format specifies
(8-byte little-endian header length, JSON header padded with spaces, raw little-endian C-order data).

Usage: make_numpy_sample.py OUT.safetensors
"""
import json
import struct
import sys

import numpy as np


def write_safetensors(path, tensors, metadata):
    header, blobs, offset = {"__metadata__": metadata}, [], 0
    for name, array in tensors.items():
        data = np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<")).tobytes()
        header[name] = {"dtype": {"float32": "F32", "float64": "F64"}[array.dtype.name],
                        "shape": list(array.shape), "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    text = json.dumps(header).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for b in blobs:
            f.write(b)


def main():
    tensors = {
        "matrix_f32": np.arange(12, dtype=np.float32).reshape(3, 4) * np.float32(0.5) - np.float32(1),
        "cube_f64": (np.arange(24, dtype=np.float64).reshape(2, 3, 4) / 7.0),
        "scalar_f32": np.array(3.25, dtype=np.float32),
        "empty_f32": np.zeros((0, 5), dtype=np.float32),
    }
    write_safetensors(sys.argv[1], tensors, {"writer": "numpy", "note": "clps test fixture"})


if __name__ == "__main__":
    main()

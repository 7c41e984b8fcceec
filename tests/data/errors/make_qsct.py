#!/usr/bin/env python3
"""Writes the broken .qsct fixtures of docs/errors.md (run once from this directory; the files
are committed). Each is a one-cell table over step 1/4 with inputs -1 and 0, broken in one place;
the checksum is right, so that the reader reaches the broken field."""
import struct


def fnv1a(data):
    h = 1469598103934665603
    for c in data:
        h = ((h ^ c) * 1099511628211) % 2**64
    return h


def text(s, length=None):
    b = s.encode()
    return struct.pack('<I', len(b) if length is None else length) + b


def table(version=1, n=1, inputs=2, step=0.25, name_length=None, layout=0, body=True, memory=None, nodes=0):
    b = b'QSCT' + struct.pack('<IIII', version, n, 1, inputs)
    b += text('e', name_length) + text('invariance')
    b += text('1/4') + struct.pack('<d', step) + text('0') + struct.pack('<d', 0.0)
    b += text('-1') + struct.pack('<d', -1.0) + text('0') + struct.pack('<d', 0.0)
    if memory is not None:
        b += struct.pack('<II', memory, nodes)
    elif body:
        b += struct.pack('<qqBB', 0, 0, layout, 2) + struct.pack('<HH', 1, 0)
    return b + struct.pack('<Q', fnv1a(b))


fixtures = {
    'qsct_unsupported_version.qsct': table(version=7),
    'qsct_implausible_dimensions.qsct': table(n=0),
    'qsct_truncated_dimensions.qsct': table(inputs=1000),
    'qsct_bad_text_length.qsct': table(name_length=1000),
    'qsct_negative_step.qsct': table(step=-0.25),
    'qsct_truncated.qsct': table(body=False),
    'qsct_bad_layout.qsct': table(layout=5),
    'qsct_memory_out_of_range.qsct': table(version=2, memory=99),
    'qsct_memory_truncated.qsct': table(version=2, memory=2, nodes=1000),
}
for name, data in fixtures.items():
    with open(name, 'wb') as f:
        f.write(data)

#!/usr/bin/env python3
"""Writes the broken .qsct fixtures of docs/errors.md (run once from this directory; the files
are committed). Each is a one-cell table over step 1/4 with inputs -1 and 0, broken in one place;
the checksum is right, so that the reader reaches the broken field."""
import struct


def fnv1a(data):
    h = 0xcbf29ce484222325  # FNV-1a, 64 bits
    for c in data:
        h = ((h ^ c) * 1099511628211) % 2**64
    return h


def text(s, length=None):
    b = s if isinstance(s, bytes) else s.encode()
    return struct.pack('<I', len(b) if length is None else length) + b


def dense(lower=0, upper=0, cells=struct.pack('<HH', 1, 0)):
    return struct.pack('<qqBB', lower, upper, 0, 2) + cells


def sparse(count, ids, upper=1):
    return struct.pack('<qqBBQ', 0, upper, 1, 2, count) + b''.join(struct.pack('<QHH', i, 1, 0) for i in ids)


# A memory-2 body of one node: window length, input, steps, the window's cells, then next_begin.
def node(window=1, begin=(0, 0)):
    return struct.pack('<BiI', window, 1, 0) + struct.pack('<q', 0) * max(window, 1) + b''.join(
        struct.pack('<Q', b) for b in begin)


def table(version=1, n=1, inputs=2, step=0.25, name='e', name_length=None, layout=0, body=True, memory=None, nodes=0,
          raw=None):
    b = b'QSCT' + struct.pack('<IIII', version, n, 1, inputs)
    b += text(name, name_length) + text('invariance')
    b += text('1/4') + struct.pack('<d', step) + text('0') + struct.pack('<d', 0.0)
    b += text('-1') + struct.pack('<d', -1.0) + text('0') + struct.pack('<d', 0.0)
    if memory is not None:
        b += struct.pack('<II', memory, nodes)
    if raw is not None:
        b += raw
    elif memory is not None:
        pass
    elif body:
        b += struct.pack('<qqBB', 0, 0, layout, 2) + struct.pack('<HH', 1, 0)
    return b + struct.pack('<Q', fnv1a(b))


fixtures = {
    'qsct_unsupported_version.qsct': table(version=7),
    'qsct_implausible_dimensions.qsct': table(n=0),
    'qsct_truncated_dimensions.qsct': table(inputs=1000),
    'qsct_bad_text_length.qsct': table(name_length=1000),
    'qsct_not_utf8.qsct': table(name=b'\xcf'),
    'qsct_negative_step.qsct': table(step=-0.25),
    'qsct_truncated.qsct': table(body=False),
    'qsct_bad_layout.qsct': table(layout=5),
    'qsct_memory_out_of_range.qsct': table(version=2, memory=99),
    'qsct_memory_truncated.qsct': table(version=2, memory=2, nodes=1000),
    'qsct_box_too_large.qsct': table(raw=dense(-2**63, 2**63 - 1)),
    'qsct_input_out_of_range.qsct': table(raw=dense(cells=struct.pack('<HH', 5, 0))),
    'qsct_dense_size.qsct': table(raw=dense(cells=struct.pack('<HHH', 1, 0, 0))),
    'qsct_sparse_size.qsct': table(raw=sparse(2, [0])),
    'qsct_sparse_order.qsct': table(raw=sparse(2, [1, 0])),
    'qsct_memory_node.qsct': table(version=2, memory=2, nodes=1, raw=node(window=0)),
    'qsct_memory_next_begin.qsct': table(version=2, memory=2, nodes=1, raw=node(begin=(1, 1))),
    'qsct_memory_next_size.qsct': table(version=2, memory=2, nodes=1, raw=node(begin=(0, 1))),
}
for name, data in fixtures.items():
    with open(name, 'wb') as f:
        f.write(data)

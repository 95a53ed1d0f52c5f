#!/usr/bin/env python3
"""Bytes a glTF file spends on its animations' sampler data: the bufferViews the sampler accessors use (their
EXT_meshopt_compression byteLength when the view is meshopt-compressed) plus our EXT_tdct_compression track
streams. Usage: animation_bytes.py FILE... (prints "FILE BYTES" per file)."""
import json
import struct
import sys


def load_json(path):
    data = open(path, 'rb').read()
    if data[:4] == b'glTF':
        length = struct.unpack_from('<I', data, 12)[0]
        return json.loads(data[20:20 + length])
    return json.loads(data)


def animation_bytes(doc):
    views = set()
    for animation in doc.get('animations', []):
        ext = animation.get('extensions', {}).get('EXT_tdct_compression')
        if ext:
            views.add(ext['bufferView'])
        for sampler in animation['samplers']:
            for key in ('input', 'output'):
                accessor = doc['accessors'][sampler[key]]
                if 'bufferView' in accessor:
                    views.add(accessor['bufferView'])
    total = 0
    for v in views:
        view = doc['bufferViews'][v]
        meshopt = view.get('extensions', {}).get('EXT_meshopt_compression')
        total += meshopt['byteLength'] if meshopt else view['byteLength']
    return total


if __name__ == '__main__':
    for path in sys.argv[1:]:
        print(path, animation_bytes(load_json(path)))

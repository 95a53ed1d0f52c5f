#!/usr/bin/env python3
"""Bytes a glTF file spends on each part: json (the JSON text), geometry (mesh attributes, indices, skins' inverse
bind matrices, KHR_draco_mesh_compression streams), motion (morph targets and EXT_tdct_compression motion
streams), tracks (animation sampler data and EXT_tdct_compression track streams), images (embedded image views
and external image files) and other (views nothing above names). A meshopt-compressed view counts its
EXT_meshopt_compression byteLength (its fallback buffer holds no bytes). A view several parts share counts for the
first of geometry, motion, tracks, images. With --json, also "gzip": gzip -9 (zlib level 9) of each part's bytes
concatenated, which is what a part costs a web server that gzips the file, to a few bytes.
Usage: file_parts.py [--json] FILE... (one line per file)."""
import json
import os
import struct
import sys
import zlib
from urllib.parse import unquote


def load(path):
    """(JSON document, JSON text bytes, BIN chunk bytes or None)."""
    data = open(path, 'rb').read()
    if data[:4] == b'glTF':
        length = struct.unpack_from('<I', data, 12)[0]
        text = data[20:20 + length]
        rest = data[20 + length:]
        bin_chunk = rest[8:8 + struct.unpack_from('<I', rest, 0)[0]] if len(rest) >= 8 else None
        return json.loads(text), text, bin_chunk
    return json.loads(data), data, None


def buffer_bytes(path, doc, bin_chunk):
    out = []
    for i, buffer in enumerate(doc.get('buffers', [])):
        uri = buffer.get('uri')
        if uri is None:
            out.append(bin_chunk if i == 0 and bin_chunk is not None else b'')
        elif uri.startswith('data:'):
            import base64
            out.append(base64.b64decode(uri.split(',', 1)[1]))
        else:
            file = os.path.join(os.path.dirname(path), unquote(uri))
            out.append(open(file, 'rb').read() if os.path.exists(file) else b'')
    return out


def parts(path):
    doc, json_text, bin_chunk = load(path)
    json_bytes = len(json_text)
    accessors = doc.get('accessors', [])
    owner = {}

    def claim(view, part):
        if view is not None and view not in owner:
            owner[view] = part

    def claim_accessor(index, part):
        if index is None or index >= len(accessors):
            return
        accessor = accessors[index]
        claim(accessor.get('bufferView'), part)
        sparse = accessor.get('sparse')
        if sparse:
            claim(sparse['indices'].get('bufferView'), part)
            claim(sparse['values'].get('bufferView'), part)

    for mesh in doc.get('meshes', []):
        for prim in mesh.get('primitives', []):
            ext = prim.get('extensions', {})
            claim(ext.get('KHR_draco_mesh_compression', {}).get('bufferView'), 'geometry')
            for index in prim.get('attributes', {}).values():
                claim_accessor(index, 'geometry')
            claim_accessor(prim.get('indices'), 'geometry')
    for skin in doc.get('skins', []):
        claim_accessor(skin.get('inverseBindMatrices'), 'geometry')
    for mesh in doc.get('meshes', []):
        for prim in mesh.get('primitives', []):
            claim(prim.get('extensions', {}).get('EXT_tdct_compression', {}).get('bufferView'), 'motion')
            for target in prim.get('targets', []):
                for index in target.values():
                    claim_accessor(index, 'motion')
    for animation in doc.get('animations', []):
        claim(animation.get('extensions', {}).get('EXT_tdct_compression', {}).get('bufferView'), 'tracks')
        for sampler in animation.get('samplers', []):
            claim_accessor(sampler.get('input'), 'tracks')
            claim_accessor(sampler.get('output'), 'tracks')
    result = {'json': json_bytes, 'geometry': 0, 'motion': 0, 'tracks': 0, 'images': 0, 'other': 0}
    data = {k: [] for k in result}
    data['json'].append(json_text)
    for image in doc.get('images', []):
        claim(image.get('bufferView'), 'images')
        uri = image.get('uri')
        if uri and not uri.startswith('data:'):
            file = os.path.join(os.path.dirname(path), unquote(uri))
            if os.path.exists(file):
                result['images'] += os.path.getsize(file)
                data['images'].append(open(file, 'rb').read())
    buffers = buffer_bytes(path, doc, bin_chunk)
    for i, view in enumerate(doc.get('bufferViews', [])):
        meshopt = view.get('extensions', {}).get('EXT_meshopt_compression')
        source = meshopt or view
        part = owner.get(i, 'other')
        result[part] += source['byteLength']
        b = source.get('buffer', 0)
        if b < len(buffers):
            offset = source.get('byteOffset', 0)
            data[part].append(buffers[b][offset:offset + source['byteLength']])
    result['gzip'] = {k: len(zlib.compress(b''.join(v), 9)) if any(v) else 0 for k, v in data.items()}
    return result


if __name__ == '__main__':
    as_json = sys.argv[1:2] == ['--json']
    for path in sys.argv[2 if as_json else 1:]:
        p = parts(path)
        if as_json:
            print(json.dumps(p, separators=(',', ':')))
        else:
            gz = p.pop('gzip')
            print(path + ' ' + ' '.join('%s=%d (gz %d)' % (k, v, gz[k]) for k, v in p.items()))

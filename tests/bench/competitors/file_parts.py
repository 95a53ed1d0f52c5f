#!/usr/bin/env python3
"""Bytes a glTF file spends on each part: json (the JSON text), geometry (mesh attributes, indices, skins' inverse
bind matrices, KHR_draco_mesh_compression streams), motion (morph targets and EXT_tdct_compression motion
streams), tracks (animation sampler data and EXT_tdct_compression track streams), images (embedded image views
and external image files) and other (views nothing above names). A meshopt-compressed view counts its
EXT_meshopt_compression byteLength (its fallback buffer holds no bytes). A view several parts share counts for the
first of geometry, motion, tracks, images. Usage: file_parts.py [--json] FILE... (one line per file)."""
import json
import os
import struct
import sys


def load(path):
    data = open(path, 'rb').read()
    if data[:4] == b'glTF':
        length = struct.unpack_from('<I', data, 12)[0]
        return json.loads(data[20:20 + length]), length
    return json.loads(data), len(data)


def parts(path):
    doc, json_bytes = load(path)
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
    for image in doc.get('images', []):
        claim(image.get('bufferView'), 'images')
        uri = image.get('uri')
        if uri and not uri.startswith('data:'):
            from urllib.parse import unquote
            file = os.path.join(os.path.dirname(path), unquote(uri))
            if os.path.exists(file):
                result['images'] += os.path.getsize(file)
    for i, view in enumerate(doc.get('bufferViews', [])):
        meshopt = view.get('extensions', {}).get('EXT_meshopt_compression')
        result[owner.get(i, 'other')] += meshopt['byteLength'] if meshopt else view['byteLength']
    return result


if __name__ == '__main__':
    as_json = sys.argv[1:2] == ['--json']
    for path in sys.argv[2 if as_json else 1:]:
        p = parts(path)
        print(json.dumps(p) if as_json else path + ' ' + ' '.join('%s=%d' % kv for kv in p.items()))

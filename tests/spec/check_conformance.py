#!/usr/bin/env python3
"""ctest conformance_vectors: the conformance vectors of extension_spec/conformance/ decode, with our decoder and
with the spec's reference decoder, to exactly the accessor hashes of manifest.json, and together cover every
required coding path.

usage: check_conformance.py SOURCE_ROOT GLTF_TDCT

1. The manifest lists exactly make_vectors.py's required paths, every vector file has its recorded SHA-256, the
   coding paths each vector covers, read again from its stream bytes, are the recorded ones, and together they
   cover every required path.
2. Our decoder: `gltf-tdct decompress` of every vector (all layers, every shorter layer prefix, every single level
   of detail) gives the recorded hashes.
3. Every vector's extension objects follow the schemas, and its layerByteOffsets are the stream's layer ends.
4. The reference decoder (reference_decoder.py, from the spec alone, with reference_loader.py for the glTF side)
   gives the same hashes. It cannot decode Draco: a Draco-coded base is taken from our decoder's output once its
   hash matched the manifest, so the base values stay pinned.
"""
import os, subprocess, sys, tempfile

ROOT = os.path.abspath(sys.argv[1]) if len(sys.argv) == 3 else sys.exit(__doc__)
TOOL = os.path.abspath(sys.argv[2])
HERE = os.path.dirname(os.path.abspath(__file__))
CONFORMANCE = os.path.join(ROOT, "extension_spec", "conformance")
sys.path.insert(0, HERE); sys.path.insert(0, CONFORMANCE)
import json  # noqa: E402
import gltf_io  # noqa: E402
import make_vectors  # noqa: E402
import reference_loader  # noqa: E402

FAILURES = []


def check(condition, message):
    if not condition: FAILURES.append(message)
    return condition


def decompress(glb, out, *options):
    subprocess.run([TOOL, "decompress", glb, out, "--quiet"] + list(options), check=True)
    return gltf_io.Gltf(out)


def values_of(doc, path):
    return doc.accessor_values(gltf_io.resolve(doc, path))


def check_json(name, doc):
    """The vector's extension objects follow the schemas and the file-level rules of the spec's Conformance section
    (declared extensions, layerByteOffsets equal to the stream's layer ends)."""
    import check_spec
    schemas = os.path.join(ROOT, "extension_spec", "EXT_tdct_compression", "schema")
    with open(os.path.join(schemas, "mesh.primitive.EXT_tdct_compression.schema.json")) as f: primitive_schema = json.load(f)
    with open(os.path.join(schemas, "animation.EXT_tdct_compression.schema.json")) as f: animation_schema = json.load(f)
    for key in ("extensionsUsed", "extensionsRequired"):
        check(gltf_io.EXTENSION in doc.json.get(key, []), "%s: %s lacks %s" % (name, key, gltf_io.EXTENSION))
    for m, p, prim in gltf_io.compressed_primitives(doc):
        ext = prim["extensions"][gltf_io.EXTENSION]
        check_spec.validate(ext, primitive_schema, "%s: meshes[%d].primitives[%d]" % (name, m, p))
        h = reference_loader.ref.parse(doc.view_bytes(ext["bufferView"]))
        ends = []; end = h["payload"]
        for layer in h["ly"]:
            end += sum(size for size, _crc in layer["subs"]); ends.append(end)  # every range's substream
        check(ext.get("layerByteOffsets", ends) == ends, "%s: layerByteOffsets are not the layer ends" % name)
    for i, anim in gltf_io.compressed_animations(doc):
        check_spec.validate(anim["extensions"][gltf_io.EXTENSION], animation_schema, "%s: animations[%d]" % (name, i))
    FAILURES.extend(check_spec.FAILURES); del check_spec.FAILURES[:]


def check_ours(name, entry, glb, tmp):
    """Our decoder against the manifest; returns its full decode (the reference check takes Draco bases from it)."""
    full = decompress(glb, os.path.join(tmp, name + ".full.glb"))
    for path, digest in entry["decoded"]:
        check(gltf_io.sha256_floats(values_of(full, path)) == digest, "%s: our decoder: %s differs" % (name, path))
    targets = [p for p, _ in entry["decoded"] if ".targets[" in p]
    for j, digest in entry.get("prefixes", {}).items():
        part = decompress(glb, os.path.join(tmp, "%s.layers%s.glb" % (name, j)), "--layers", j)
        got = gltf_io.sha256_floats([x for p in targets for x in values_of(part, p)])
        check(got == digest, "%s: our decoder: the targets of the %s-layer prefix differ" % (name, j))
    for l, want in entry.get("levels", {}).items():
        part = os.path.join(tmp, "%s.level%s.glb" % (name, l))
        decompress(glb, part, "--level", l)
        check(make_vectors.level_hashes(part, level_channels(entry)) == want,
              "%s: our decoder: level %s written alone differs" % (name, l))
    return full


def level_channels(entry):
    return [c["attribute"] for c in entry["streams"][0]["channels"]]


def check_reference(name, entry, doc, ours):
    """The spec's reference decoder and loader against the manifest."""
    want = dict((p, d) for p, d in entry["decoded"])
    targets_order = [p for p, _ in entry["decoded"] if ".targets[" in p]
    got = {}; prefix_values = {}; level_inputs = None
    for m, p, prim in gltf_io.compressed_primitives(doc):
        where = "meshes[%d].primitives[%d]" % (m, p)
        ext = prim["extensions"][gltf_io.EXTENSION]
        bases = {}
        for attribute in ext["channels"]:
            path = "%s.attributes.%s" % (where, attribute)
            if "KHR_draco_mesh_compression" in prim["extensions"]:
                values = values_of(ours, path)       # Draco's decode, by our decoder; checked in check_ours
            else:
                values = doc.accessor_values(prim["attributes"][attribute])
            bases[attribute] = values; got[path] = values
        targets, order = reference_loader.primitive_targets(doc, prim, bases)
        for (t, attribute), values in targets.items():
            got["%s.targets[%d].%s" % (where, t, attribute)] = values
        for j in entry.get("prefixes", {}):
            partial, _ = reference_loader.primitive_targets(doc, prim, bases, int(j))
            for (t, attribute), values in partial.items():
                prefix_values.setdefault(j, {})["%s.targets[%d].%s" % (where, t, attribute)] = values
        if "lod" in ext:
            level_inputs = (prim, {a: (4 if a == "TANGENT" else 3, bases[a]) for a in ext["channels"]}, targets, order)
    for i, anim in gltf_io.compressed_animations(doc):
        _, tracks = reference_loader.animation_tracks(doc, anim)
        for accessor, values in tracks.items():
            got[gltf_io.sampler_path(anim, i, accessor)] = values
    check(sorted(got) == sorted(want), "%s: reference decoder: decodes other accessors than the manifest lists" % name)
    for path, values in got.items():
        check(gltf_io.sha256_floats(values) == want.get(path), "%s: reference decoder: %s differs" % (name, path))
    for j, digest in entry.get("prefixes", {}).items():
        joined = [x for p in targets_order for x in prefix_values[j][p]]
        check(gltf_io.sha256_floats(joined) == digest, "%s: reference decoder: %s-layer prefix differs" % (name, j))
    for l, level_want in entry.get("levels", {}).items():
        prim, base_values, targets, order = level_inputs
        level = reference_loader.single_level(doc, prim, int(l), base_values, targets, order)
        channels = level_channels(entry)
        target_count = len(prim["targets"])
        got_level = dict(
            vertices=len(level["attributes.POSITION"]) // 3,
            attributes=gltf_io.sha256_floats([x for a in channels for x in level["attributes." + a]]),
            targets=gltf_io.sha256_floats([x for t in range(target_count) for a in channels
                                           for x in level["targets[%d].%s" % (t, a)]]),
            indices=gltf_io.sha256_indices(level["indices"]))
        check(got_level == level_want, "%s: reference loader: level %s written alone differs" % (name, l))


def main():
    with open(os.path.join(CONFORMANCE, "manifest.json")) as f:
        manifest = json.load(f)
    check(manifest["required_paths"] == make_vectors.REQUIRED_PATHS,
          "manifest.json lists other required paths than make_vectors.py (regenerate it)")
    check([v["file"] for v in manifest["vectors"]] == ["vectors/%s.glb" % n for n, _, _ in make_vectors.VECTORS],
          "manifest.json lists other vectors than make_vectors.py (regenerate it)")
    covered = set()
    with tempfile.TemporaryDirectory() as tmp:
        for entry in manifest["vectors"]:
            name = os.path.splitext(os.path.basename(entry["file"]))[0]
            glb = os.path.join(CONFORMANCE, entry["file"])
            if not check(os.path.isfile(glb) and gltf_io.sha256_file(glb) == entry["sha256"],
                         "%s: missing, or not the file the manifest describes" % name):
                continue
            try:
                doc = gltf_io.Gltf(glb)
                covers, _ = make_vectors.stream_paths(doc)
                check(covers == entry["covers"], "%s: covers %s, the manifest says %s" % (name, covers, entry["covers"]))
                covered.update(covers)
                check_json(name, doc)
                ours = check_ours(name, entry, glb, tmp)
                check_reference(name, entry, doc, ours)
            except Exception as e:  # a decoder that rejects a vector, or a loader step that cannot follow it
                check(False, "%s: %s: %s" % (name, type(e).__name__, e))
    missing = [p for p in make_vectors.REQUIRED_PATHS if p not in covered]
    check(not missing, "no vector covers " + ", ".join(missing))
    for message in FAILURES:
        print("FAIL:", message)
    if FAILURES:
        return 1
    print("%d conformance vectors: our decoder and the reference decoder match the manifest (%d accessors, %d "
          "prefixes, %d single levels); %d required paths covered" % (
              len(manifest["vectors"]), sum(len(v["decoded"]) for v in manifest["vectors"]),
              sum(len(v.get("prefixes", {})) for v in manifest["vectors"]),
              sum(len(v.get("levels", {})) for v in manifest["vectors"]), len(make_vectors.REQUIRED_PATHS)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Reading glTF / GLB files, accessors and EXT_tdct_compression streams for the conformance vectors.

Standard library only. Used by make_vectors.py (which writes manifest.json) and by tests/spec/check_conformance.py
(which checks our decoder and the spec's reference decoder against it)."""
import base64, hashlib, json, os, re, struct, sys

COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
FORMATS = {5120: "b", 5121: "B", 5122: "h", 5123: "H", 5125: "I", 5126: "f"}
NORMALISED_MAX = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
EXTENSION = "EXT_tdct_compression"


class Gltf:
    """A .glb or .gltf with its buffers (data: URIs or files next to it)."""

    def __init__(self, path):
        with open(path, "rb") as f:
            data = f.read()
        self.buffers = []
        if data[:4] == b"glTF":
            length = struct.unpack_from("<I", data, 8)[0]
            offset = 12; chunks = []
            while offset < length:
                size, kind = struct.unpack_from("<II", data, offset)
                chunks.append((kind, data[offset + 8:offset + 8 + size])); offset += 8 + size
            self.json = json.loads(chunks[0][1].decode("utf-8"))
            binary = next((c for k, c in chunks if k == 0x004E4942), b"")
        else:
            self.json = json.loads(data.decode("utf-8")); binary = b""
        for b in self.json.get("buffers", []):
            uri = b.get("uri")
            if uri is None: self.buffers.append(binary)
            elif uri.startswith("data:"): self.buffers.append(base64.b64decode(uri.split(",", 1)[1]))
            else:
                with open(os.path.join(os.path.dirname(path), uri), "rb") as f: self.buffers.append(f.read())

    def view_bytes(self, index):
        v = self.json["bufferViews"][index]
        start = v.get("byteOffset", 0)
        return self.buffers[v["buffer"]][start:start + v["byteLength"]]

    def accessor_values(self, index, as_float=True):
        """The accessor's elements, flattened: floats (normalised integers as glTF 2.0 section 3.11 converts them,
        in binary32) or, with as_float False, integers as stored."""
        a = self.json["accessors"][index]
        n = COMPONENTS[a["type"]]; fmt = FORMATS[a["componentType"]]; size = struct.calcsize(fmt)
        v = self.json["bufferViews"][a["bufferView"]]
        data = self.buffers[v["buffer"]]
        stride = v.get("byteStride", n * size)
        base = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        out = []
        for e in range(a["count"]):
            out.extend(struct.unpack_from("<%d%s" % (n, fmt), data, base + e * stride))
        if as_float and a["componentType"] != 5126:
            if a.get("normalized"):
                m = NORMALISED_MAX[a["componentType"]]
                out = [max(f32(x / m), -1.0) if fmt in "bh" else f32(x / m) for x in out]
            else:
                out = [float(x) for x in out]
        return out


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def sha256_floats(values):
    """SHA-256 (hex) of the values as little-endian binary32, in order: what the manifest stores per accessor."""
    return hashlib.sha256(struct.pack("<%df" % len(values), *values)).hexdigest()


def sha256_indices(values):
    """SHA-256 (hex) of index values as little-endian u32, whatever the accessor's componentType."""
    return hashlib.sha256(struct.pack("<%dI" % len(values), *values)).hexdigest()


def sha256_file(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def compressed_primitives(doc):
    """(mesh index, primitive index, primitive) of every primitive with EXT_tdct_compression."""
    for m, mesh in enumerate(doc.json.get("meshes", [])):
        for p, prim in enumerate(mesh.get("primitives", [])):
            if EXTENSION in prim.get("extensions", {}):
                yield m, p, prim


def compressed_animations(doc):
    for i, anim in enumerate(doc.json.get("animations", [])):
        if EXTENSION in anim.get("extensions", {}):
            yield i, anim


def decoded_accessor_paths(doc):
    """(path, accessor index) of every accessor the extension gives values to: the base attributes of a compressed
    primitive (decoded by Draco when it is Draco-coded), its targets, and the sampler accessors an animation's
    stream fills (named by the first sampler that uses them). The paths name the same accessors in a compressed
    file and in its decompressed form, whatever the accessor numbering."""
    out = []
    for m, p, prim in compressed_primitives(doc):
        ext = prim["extensions"][EXTENSION]
        where = "meshes[%d].primitives[%d]" % (m, p)
        for name in ext["channels"]:
            out.append(("%s.attributes.%s" % (where, name), prim["attributes"][name]))
        for t, target in enumerate(prim["targets"]):
            for name in ext["channels"]:
                out.append(("%s.targets[%d].%s" % (where, t, name), target[name]))
    for i, anim in compressed_animations(doc):
        for a in anim["extensions"][EXTENSION]["accessors"]:
            out.append((sampler_path(anim, i, a), a))
    return out


def sampler_path(anim, index, accessor):
    for j, s in enumerate(anim["samplers"]):
        for role in ("input", "output"):
            if s[role] == accessor:
                return "animations[%d].samplers[%d].%s" % (index, j, role)
    raise ValueError("accessor %d is no sampler data of animation %d" % (accessor, index))


def resolve(doc, path):
    """The accessor index that a path of decoded_accessor_paths names in `doc`."""
    m = re.fullmatch(r"meshes\[(\d+)\]\.primitives\[(\d+)\]\.(attributes|targets\[(\d+)\])\.(\w+)", path)
    if m:
        prim = doc.json["meshes"][int(m.group(1))]["primitives"][int(m.group(2))]
        table = prim["attributes"] if m.group(3) == "attributes" else prim["targets"][int(m.group(4))]
        return table[m.group(5)]
    m = re.fullmatch(r"animations\[(\d+)\]\.samplers\[(\d+)\]\.(input|output)", path)
    if m:
        return doc.json["animations"][int(m.group(1))]["samplers"][int(m.group(2))][m.group(3)]
    raise ValueError("not an accessor path: " + path)


# ---- Stream headers --------------------------------------------------------------------------------------------

def motion_header(s):
    """The fields of a motion stream header (stream_type 0) that say which coding paths it uses, as the spec's
    reference decoder parses them (one place to change when the header changes); flags is byte 7, common to every
    stream type."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "spec"))
    import reference_decoder as ref
    h = ref.parse(s)
    return dict(version=(s[4], s[5]), stream_type=s[6], flags=s[7], V=h["V"], F=h["F"], N=h["N"], K=h["K"],
                A=h["A"], affine_predictor=h["ap"], C=h["C"], L=h["L"], R=h["R"],
                channels=[dict(type=c["type"], predictor=c["pred"], coefficient_prediction=c["cpred"],
                               transform=c["transform"])
                          for c in h["ch"]])

#!/usr/bin/env python3
"""Keeps extension_spec/EXT_tdct_compression in agreement with the decoder sources.

1. The header / channel record / layer record tables of the spec's "Appendix: Bitstream" (markdown tables with
   columns Offset | Size | Type | Field) are contiguous, their sizes match kHeaderBytes, kChannelRecordBytes and
   kLayerRecordBytes (and the 2.0 range table, range start, layer and substream records), and every field sits at
   the offset parse_header() reads it from and in the order write_header() writes it.
2. Every constant and enum value of tdct_format.h (and the range coder / Exp-Golomb constants) appears in the spec
   with the same number.
3. The spec's example JSON validates against the schema (a hand-written subset of JSON Schema) and satisfies the
   extension's JSON-level conformance rules.
4. An independent decoder written from the spec alone (reference_decoder.py) decodes the frozen golden streams of
   tests/codec/golden (format 1.0 and 2.0) bit-exactly.
5. Keyed-track streams (stream_type 1, tdct_track_format.h): the "Track stream header" table matches what
   parse_track_header() reads and write_track_header() writes and kTrackHeaderBytes; every constant and enum value
   of tdct_track_format.h is given in the spec; every context model of TrackModels is named in the spec's "Track
   context models" table; the animation example JSON validates against the animation schema and follows the
   listed-accessor rules; the reference decoder decodes golden_v1_0_tracks.tdct to golden_v1_0_tracks.f32 bit for
   bit.

Usage: check_spec.py <source root>. Standard library only.
"""
import json
import os
import re
import sys

FAILURES = []


def check(condition, message):
    if not condition:
        FAILURES.append(message)
    return condition


def read(root, *parts):
    with open(os.path.join(root, *parts), encoding="utf-8") as f:
        return f.read()


# ---- C++ constants ------------------------------------------------------------------------------------------

def eval_cpp_int(expr, known=None):
    """Evaluates a constant integer expression such as `(int64_t(1) << 30) - 1` or `1u << kProbBits`."""
    e = re.sub(r"\bk\w+", lambda m: str((known or {})[m.group(0)]) if m.group(0) in (known or {}) else m.group(0), expr)
    e = re.sub(r"\b(?:u?int\d+_t|size_t)\s*\(", "(", e)
    e = re.sub(r"(\d+)(?:ull|ll|ul|u|l)\b", r"\1", e, flags=re.I)
    if not re.fullmatch(r"[0-9()<>+\-* ]+", e):
        raise ValueError("not a constant integer expression: " + expr)
    return int(eval(e, {"__builtins__": {}}))  # only digits and operators, checked above


def cpp_constants(source):
    """name -> value for `constexpr <int type> kName = expr;` and for enumerators `kName = N`."""
    out = {}
    source = re.sub(r"//[^\n]*", "", source)
    for m in re.finditer(r"constexpr\s+(?:u?int\d+_t|int)\s+(k\w+)\s*=\s*([^;]+);", source):
        out[m.group(1)] = eval_cpp_int(m.group(2), out)
    for body in re.findall(r"enum\s+\w+\s*:\s*\w+\s*\{(.*?)\}", source, re.S):
        for m in re.finditer(r"(k\w+)\s*=\s*(\d+)", body):
            out[m.group(1)] = int(m.group(2))
    return out


# ---- Markdown ------------------------------------------------------------------------------------------------

def split_row(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def tables(markdown):
    """Yields (heading, header cells, rows) for every markdown table."""
    heading = ""
    lines = markdown.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("#"):
            heading = line.lstrip("#").strip()
        if line.startswith("|") and i + 1 < len(lines) and re.fullmatch(r"\|[\s:|-]+\|?", lines[i + 1].strip()):
            header = split_row(line)
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(split_row(lines[i]))
                i += 1
            yield heading, header, rows
            continue
        i += 1


def unquote(cell):
    return cell.strip().strip("`")


TYPE_SIZES = {"u8": 1, "u16": 2, "u32": 4, "f32": 4}


def type_size(t):
    m = re.fullmatch(r"(u8|u16|u32|f32)(?:\[(\d+)\])?", t)
    if not m:
        return None
    return TYPE_SIZES[m.group(1)] * int(m.group(2) or 1)


def layout_table(markdown, heading):
    for h, header, rows in tables(markdown):
        if h == heading and header[:4] == ["Offset", "Size", "Type", "Field"]:
            return [(int(r[0]), int(r[1]), r[2], unquote(r[3])) for r in rows]
    return None


# ---- What the code reads and writes --------------------------------------------------------------------------

def function_body(source, signature):
    start = source.index(signature)
    depth = 0
    for i in range(source.index("{", start), len(source)):
        depth += {"{": 1, "}": -1}.get(source[i], 0)
        if depth == 0:
            return source[start:i + 1]
    raise ValueError("unbalanced braces after " + signature)


READ_SIZES = {"read_u16": 2, "read_u32": 4, "read_f32": 4}


# The record kinds: (spec table heading, size constant). parse_header() and write_header() mark where each kind's
# code starts with a "// layout: <heading>" comment; the code before the first mark is the header.
RECORD_KINDS = [("Header", "kHeaderBytes"), ("Range table", "kRangeTableBytes"), ("Range start", "kRangeStartBytes"),
                ("Channel record", "kChannelRecordBytes"), ("Layer record", "kLayerRecord2Bytes"),
                ("Substream record", "kSubstreamRecordBytes"), ("Layer record (1.0)", "kLayerRecordBytes")]


def layout_sections(body):
    """heading -> the code of that record kind, split at the "// layout: <heading>" marks."""
    marks = [(m.start(), m.group(1).strip()) for m in re.finditer(r"// layout: ([^\n]+)", body)]
    sections = {"Header": body[:marks[0][0]] if marks else body}
    for i, (at, heading) in enumerate(marks):
        sections[heading] = body[at:marks[i + 1][0] if i + 1 < len(marks) else len(body)]
    return sections


def field_name(lvalue):
    """`h.layers[j].first_band` -> first_band, `h.range_first[r]` -> range_first, `const uint32_t crc32` -> crc32."""
    return re.sub(r"\[[^\]]*\]", "", lvalue).split(".")[-1].split()[-1]


def parse_offsets(body):
    """Field offsets and sizes that parse_header() reads, per record kind (header: from p, records: from q)."""
    out = []
    sections = layout_sections(body)
    for heading, _ in RECORD_KINDS:
        src = sections.get(heading, "")
        fields = {}
        if heading == "Header":
            if "memcmp(p, format::kMagic, 4)" in src:
                fields["magic"] = (0, 4)
            for m in re.finditer(r"h\.(\w+) = p\[(\d+)\];", src):
                fields[m.group(1)] = (int(m.group(2)), 1)
            for m in re.finditer(r"h\.(\w+) = (read_u16|read_u32|read_f32)\(p \+ (\d+)\);", src):
                fields[m.group(1)] = (int(m.group(3)), READ_SIZES[m.group(2)])
            for m in re.finditer(r"for \(int i = 0; i < (\d+); \+\+i\) h\.(\w+)\[i\] = read_f32\(p \+ (\d+) \+ 4 \* i\);", src):
                fields[m.group(2)] = (int(m.group(3)), 4 * int(m.group(1)))
        else:
            for m in re.finditer(r"([\w.\[\] ]+?) = q\[(\d+)\];", src):
                fields[field_name(m.group(1))] = (int(m.group(2)), 1)
            for m in re.finditer(r"([\w.\[\] ]+?) = (read_u16|read_u32|read_f32)\(q(?: \+ (\d+))?\);", src):
                fields[field_name(m.group(1))] = (int(m.group(3) or 0), READ_SIZES[m.group(2)])
            for m in re.finditer(r"read_u16\(q \+ (\d+)\) != 0", src):
                fields["reserved"] = (int(m.group(1)), 2)
            for m in re.finditer(r"q\[(\d+)\] != 0", src):
                fields["reserved"] = (int(m.group(1)), 1)
        out.append(fields)
    return out


PUT_TYPES = {"put_u8": "u8", "put_u16": "u16", "put_u32": "u32", "put_f32": "f32"}


def write_order(body):
    """(field, type) in the order write_header() writes them, per record kind."""
    sections = layout_sections(body)
    out = []
    for heading, _ in RECORD_KINDS:
        src = sections.get(heading, "")
        fields = []
        if "format::kMagic" in src:
            fields.append(("magic", "u8[4]"))
        for m in re.finditer(r"(?:for \(int i = 0; i < (\d+); \+\+i\) )?(put_u8|put_u16|put_u32|put_f32)\(out, ([^)]*)\)",
                             src):
            count, put, arg = m.group(1), m.group(2), m.group(3).strip()
            t = PUT_TYPES[put] + ("[%s]" % count if count else "")
            name = "reserved" if arg == "0" else re.sub(r"\[\w+\]$", "", arg).split(".")[-1]
            fields.append((name, t))
        out.append(fields)
    return out


# ---- Minimal JSON Schema subset ------------------------------------------------------------------------------

JSON_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
    "boolean": lambda v: isinstance(v, bool),
}


def validate(value, schema, path):
    t = schema.get("type")
    if t and not check(JSON_TYPES[t](value), "%s: expected %s, got %r" % (path, t, value)):
        return
    if "enum" in schema:
        check(value in schema["enum"], "%s: %r not in %r" % (path, value, schema["enum"]))
    if "minimum" in schema and JSON_TYPES["number"](value):
        check(value >= schema["minimum"], "%s: %r < minimum %r" % (path, value, schema["minimum"]))
    if isinstance(value, list):
        if "minItems" in schema:
            check(len(value) >= schema["minItems"], "%s: fewer than %d items" % (path, schema["minItems"]))
        if "maxItems" in schema:
            check(len(value) <= schema["maxItems"], "%s: more than %d items" % (path, schema["maxItems"]))
        if schema.get("uniqueItems"):
            check(len({json.dumps(v) for v in value}) == len(value), "%s: items not unique" % path)
        for i, item in enumerate(value):
            validate(item, schema.get("items", {}), "%s[%d]" % (path, i))
    if isinstance(value, dict):
        for name in schema.get("required", []):
            check(name in value, "%s: missing required property %s" % (path, name))
        for name, sub in schema.get("properties", {}).items():
            if name in value:
                validate(value[name], sub, path + "." + name)


# ---- Checks ----------------------------------------------------------------------------------------------------

def check_layouts(spec, constants, header_cpp):
    parsed = parse_offsets(function_body(header_cpp, "int parse_header("))
    written = write_order(function_body(header_cpp, "void write_header("))
    for (heading, size_name), code_offsets, code_order in zip(RECORD_KINDS, parsed, written):
        table = layout_table(spec, heading)
        if not check(table, "spec: no Offset | Size | Type | Field table under heading '%s'" % heading):
            continue
        offset = 0
        for row_offset, size, typ, field in table:
            check(row_offset == offset, "%s.%s: offset %d, expected %d (table not contiguous)" % (heading, field, row_offset, offset))
            check(type_size(typ) == size, "%s.%s: type %s does not have size %d" % (heading, field, typ, size))
            if check(field in code_offsets, "%s.%s: not read by parse_header()" % (heading, field)):
                check(code_offsets[field] == (row_offset, size),
                      "%s.%s: spec says offset %d size %d, parse_header() reads offset %d size %d"
                      % ((heading, field, row_offset, size) + code_offsets[field]))
            offset = row_offset + size
        check(offset == constants[size_name], "%s: table covers %d bytes, %s = %d" % (heading, offset, size_name, constants[size_name]))
        missing = set(code_offsets) - {r[3] for r in table}
        check(not missing, "%s: fields read by parse_header() missing from the spec: %s" % (heading, sorted(missing)))
        check([(r[3], r[2]) for r in table] == code_order,
              "%s: spec field order %s differs from write_header() order %s" % (heading, [(r[3], r[2]) for r in table], code_order))


def spec_numbers(spec):
    """name -> set of numbers given for `name` in a table row (first cell) or in the text as `name` = N."""
    found = {}
    for _, _, rows in tables(spec):
        for r in rows:
            if len(r) >= 2 and re.fullmatch(r"`k\w+`", r[0]):
                m = re.match(r"\s*(-?\d+)", r[1])
                if m:
                    found.setdefault(unquote(r[0]), set()).add(int(m.group(1)))
    for m in re.finditer(r"`(k\w+)`\s*=\s*(-?\d+)", spec):
        found.setdefault(m.group(1), set()).add(int(m.group(2)))
    return found


def check_constants(spec, constants):
    found = spec_numbers(spec)
    for name, value in sorted(constants.items()):
        if check(name in found, "spec: %s (= %d in the code) is not given" % (name, value)):
            check(found[name] == {value}, "spec: %s is given as %s, the code has %d" % (name, sorted(found[name]), value))
    for name in sorted(set(found) - set(constants)):
        check(False, "spec: %s is not a constant of the code" % name)


def check_schema_file(schema, filename, required):
    check(schema.get("$schema") == "https://json-schema.org/draft/2020-12/schema", "schema: $schema is not draft 2020-12")
    check(schema.get("$id") == filename, "schema: $id %r is not the file name" % schema.get("$id"))
    check(schema.get("type") == "object" and "title" in schema, "schema: needs title and type object")
    check({"$ref": "glTFProperty.schema.json"} in schema.get("allOf", []), "schema: allOf glTFProperty.schema.json missing")
    check(schema.get("required") == required, "schema %s: required is %r, expected %r" % (filename, schema.get("required"), required))
    for name, prop in schema.get("properties", {}).items():
        check(name in ("extensions", "extras") or "description" in prop, "schema %s: property %s has no description" % (filename, name))


def check_example(spec, schema):
    blocks = re.findall(r"```json\n(.*?)```", spec, re.S)
    if not check(blocks, "spec: no ```json example"):
        return
    uses = 0
    for block in blocks:
        doc = json.loads(block)
        for mi, mesh in enumerate(doc.get("meshes", [])):
            for pi, prim in enumerate(mesh.get("primitives", [])):
                ext = prim.get("extensions", {}).get("EXT_tdct_compression")
                if ext is None:
                    continue
                uses += 1
                where = "example meshes[%d].primitives[%d]" % (mi, pi)
                validate(ext, schema, where + ".extensions.EXT_tdct_compression")
                for key in ("extensionsUsed", "extensionsRequired"):
                    check("EXT_tdct_compression" in doc.get(key, []), "example: %s lacks EXT_tdct_compression" % key)
                    if "KHR_draco_mesh_compression" in prim.get("extensions", {}):
                        check("KHR_draco_mesh_compression" in doc.get(key, []), "example: %s lacks KHR_draco_mesh_compression" % key)
                targets = prim.get("targets", [])
                ft = ext.get("frameTargets", [])
                check(sorted(ft) == list(range(len(targets))), where + ": frameTargets is not a permutation of the targets")
                accessors = doc.get("accessors", [])
                count = accessors[prim["attributes"]["POSITION"]]["count"] if "POSITION" in prim.get("attributes", {}) else None
                for ti, target in enumerate(targets):
                    check(sorted(target) == sorted(ext.get("channels", [])), "%s: targets[%d] attributes differ from channels" % (where, ti))
                    for attr, index in target.items():
                        acc = accessors[index]
                        check("bufferView" not in acc and "sparse" not in acc, "%s: target accessor %d has data" % (where, index))
                        check(acc.get("componentType") == 5126 and acc.get("type") == "VEC3", "%s: target accessor %d is not FLOAT VEC3" % (where, index))
                        check(count is None or acc.get("count") == count, "%s: target accessor %d count differs from the base" % (where, index))
                        if attr == "POSITION":
                            check("min" in acc and "max" in acc, "%s: POSITION target accessor %d lacks min/max" % (where, index))
                offsets = ext.get("layerByteOffsets")
                if offsets:
                    check(all(a < b for a, b in zip(offsets, offsets[1:])), where + ": layerByteOffsets not increasing")
                    view = doc.get("bufferViews", [])[ext["bufferView"]]
                    check(offsets[-1] <= view["byteLength"], where + ": last layer ends past the bufferView")
                    check("byteStride" not in view and "target" not in view, where + ": stream bufferView has byteStride/target")
    check(uses > 0, "spec: the example uses no EXT_tdct_compression primitive")


def check_golden_decode(root):
    import struct
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import reference_decoder as ref
    golden = os.path.join(root, "tests", "codec", "golden")
    # The golden input's frame 0 (tests/codec/test_stream_safety.cpp): a 6 x 6 grid (x / 5, y / 5, 0).
    base = []
    for y in range(6):
        for x in range(6):
            base += [ref.f32(float(x) / 5.0), ref.f32(float(y) / 5.0), 0.0]
    # Format 1.0 (still decoded) and 2.0 (three vertex ranges).
    for name, major in (("golden_v1_0_grid", 1), ("golden_v2_0_grid", 2)):
        with open(os.path.join(golden, name + ".tdct"), "rb") as f:
            stream = f.read()
        with open(os.path.join(golden, name + ".f32"), "rb") as f:
            expected = f.read()
        h, out = ref.decode(stream, [base])
        check(h["major"] == major, "%s: version_major %d, expected %d" % (name, h["major"], major))
        got = b"".join(struct.pack("<f", v) for frame in out[0] for v in frame)
        check(got == expected, "reference decoder from the spec: %s decodes to different bits" % name)
        if major == 2:
            check(h["R"] > 1, "%s: expected several vertex ranges" % name)
            # A flipped bit in the last substream is caught by its CRC.
            broken = bytearray(stream)
            broken[-3] ^= 0x10
            try:
                ref.decode(bytes(broken), [base])
                check(False, "reference decoder: a flipped bit in %s's last substream is not rejected" % name)
            except ref.Reject:
                pass


# ---- Keyed-track streams (stream_type 1) -----------------------------------------------------------------------

def track_header_code(tracks_cpp):
    """(offsets read by parse_fixed_header(), (field, type) in the order write_track_header() writes them)."""
    body = function_body(tracks_cpp, "int parse_fixed_header(")
    read = {}
    if "memcmp(p, format::kMagic, 4)" in body:
        read["magic"] = (0, 4)
    for m in re.finditer(r"h\.(\w+) = p\[(\d+)\];", body):
        read[m.group(1)] = (int(m.group(2)), 1)
    for m in re.finditer(r"p\[(\d+)\] != format::kStreamKeyedTracks", body):
        read["stream_type"] = (int(m.group(1)), 1)
    for m in re.finditer(r"p\[(\d+)\] != 0\)", body):
        read["flags"] = (int(m.group(1)), 1)
    for m in re.finditer(r"h\.(\w+) = read_u32\(p \+ (\d+)\);", body):
        read[m.group(1)] = (int(m.group(2)), 4)
    for m in re.finditer(r"read_u32\(p \+ (\d+)\) != 0", body):
        read["reserved"] = (int(m.group(1)), 4)
    written = []
    body = function_body(tracks_cpp, "void write_track_header(")
    for m in re.finditer(r"std::memcpy\(p, format::kMagic, 4\)|\*p\+\+ = ([^;]+);|put_u32\(p, ([^)]+)\);", body):
        if m.group(0).startswith("std::memcpy"):
            written.append(("magic", "u8[4]"))
        elif m.group(1) is not None:
            arg = m.group(1).strip()
            name = {"format::kStreamKeyedTracks": "stream_type", "0": "flags"}.get(arg, arg.split(".")[-1])
            written.append((name, "u8"))
        else:
            arg = m.group(2).strip()
            written.append(("reserved" if arg == "0" else arg.split(".")[-1], "u32"))
    return read, written


def check_track_layout(spec, constants, tracks_cpp):
    heading = "Track stream header"
    table = layout_table(spec, heading)
    if not check(table, "spec: no Offset | Size | Type | Field table under heading '%s'" % heading):
        return
    read, written = track_header_code(tracks_cpp)
    check(len(read) >= 9, "tdct_tracks.cpp: only %d header fields found in parse_fixed_header(); has it changed?" % len(read))
    offset = 0
    for row_offset, size, typ, field in table:
        check(row_offset == offset, "%s.%s: offset %d, expected %d (table not contiguous)" % (heading, field, row_offset, offset))
        check(type_size(typ) == size, "%s.%s: type %s does not have size %d" % (heading, field, typ, size))
        if check(field in read, "%s.%s: not read by parse_fixed_header()" % (heading, field)):
            check(read[field] == (row_offset, size), "%s.%s: spec says offset %d size %d, parse_fixed_header() reads offset %d size %d"
                  % ((heading, field, row_offset, size) + read[field]))
        offset = row_offset + size
    check(offset == constants["kTrackHeaderBytes"], "%s: table covers %d bytes, kTrackHeaderBytes = %d" % (heading, offset, constants["kTrackHeaderBytes"]))
    missing = set(read) - {r[3] for r in table}
    check(not missing, "%s: fields read by parse_fixed_header() missing from the spec: %s" % (heading, sorted(missing)))
    check([(r[3], r[2]) for r in table] == written,
          "%s: spec field order %s differs from write_track_header() order %s" % (heading, [(r[3], r[2]) for r in table], written))


def track_model_names(format_h):
    """The context model names of struct TrackModels (and of its Coefficients set)."""
    body = function_body(format_h, "struct TrackModels {")
    body = re.sub(r"//[^\n]*", "", body)
    names = []
    for m in re.finditer(r"\b(?:BitModel|UIntModel|SignedModel)\s+([^;]+);", body):
        for decl in m.group(1).split(","):
            names.append(re.sub(r"\[.*", "", decl).strip())
    return names


def check_track_models(spec, format_h):
    names = track_model_names(format_h)
    check(len(names) >= 20, "tdct_track_format.h: only %d TrackModels members found; has it changed?" % len(names))
    table = None
    for h, header, rows in tables(spec):
        if h == "Track context models" and header[:1] == ["Models"]:
            table = rows
    if not check(table, "spec: no Models table under heading 'Track context models'"):
        return
    in_spec = set()
    for r in table:
        in_spec |= {re.sub(r"\[.*", "", n) for n in re.findall(r"`([\w\[\]]+)`", r[0])}
    for name in names:
        check(name in in_spec, "spec: context model %s of TrackModels is not in the Track context models table" % name)
    for name in sorted(in_spec - set(names) - {"coef"}):
        check(False, "spec: Track context models names %s, which TrackModels does not have" % name)


def check_animation_example(spec, schema):
    uses = 0
    for block in re.findall(r"```json\n(.*?)```", spec, re.S):
        doc = json.loads(block)
        accessors = doc.get("accessors", [])
        references = {}
        for mesh in doc.get("meshes", []):
            for prim in mesh.get("primitives", []):
                for index in list(prim.get("attributes", {}).values()) + ([prim["indices"]] if "indices" in prim else []):
                    references.setdefault(index, []).append(("mesh", None))
                for target in prim.get("targets", []):
                    for index in target.values():
                        references.setdefault(index, []).append(("mesh", None))
        for skin in doc.get("skins", []):
            if "inverseBindMatrices" in skin:
                references.setdefault(skin["inverseBindMatrices"], []).append(("skin", None))
        for ai, anim in enumerate(doc.get("animations", [])):
            for si, sampler in enumerate(anim.get("samplers", [])):
                references.setdefault(sampler["input"], []).append(("input", (ai, si)))
                references.setdefault(sampler["output"], []).append(("output", (ai, si)))
        for ai, anim in enumerate(doc.get("animations", [])):
            ext = anim.get("extensions", {}).get("EXT_tdct_compression")
            if ext is None:
                continue
            uses += 1
            where = "example animations[%d]" % ai
            validate(ext, schema, where + ".extensions.EXT_tdct_compression")
            for key in ("extensionsUsed", "extensionsRequired"):
                check("EXT_tdct_compression" in doc.get(key, []), "example: %s lacks EXT_tdct_compression" % key)
            listed = ext.get("accessors", [])
            check(len(set(listed)) == len(listed), where + ": an accessor is listed twice")
            samplers = anim.get("samplers", [])
            paths = {}
            for channel in anim.get("channels", []):
                paths.setdefault(channel["sampler"], set()).add(channel["target"]["path"])
            for index in listed:
                acc = accessors[index]
                refs = references.get(index, [])
                roles = {r for r, _ in refs}
                check(roles in ({"input"}, {"output"}) and all(w[0] == ai for _, w in refs),
                      "%s: accessor %d is not only an input or only an output of this animation's samplers" % (where, index))
                check(not {"bufferView", "byteOffset", "sparse", "normalized"} & set(acc), "%s: accessor %d has data" % (where, index))
                check(acc.get("componentType") == 5126, "%s: accessor %d is not FLOAT" % (where, index))
                if roles == {"input"}:
                    check(acc.get("type") == "SCALAR" and "min" in acc and "max" in acc, "%s: input accessor %d is not SCALAR with min/max" % (where, index))
                if roles == {"output"}:
                    shapes = set()
                    for _, (_, si) in refs:
                        s = samplers[si]
                        groups = 3 if s.get("interpolation") == "CUBICSPLINE" else 1
                        path = paths.get(si, set())
                        check(len(path) == 1, "%s: sampler %d drives %d paths" % (where, si, len(path)))
                        shapes.add((groups, accessors[s["input"]]["count"], tuple(sorted(path))))
                    check(len(shapes) == 1, "%s: the samplers of output accessor %d disagree" % (where, index))
                    groups, keys, path = shapes.pop()
                    expected = {("translation",): "VEC3", ("scale",): "VEC3", ("rotation",): "VEC4", ("weights",): "SCALAR"}.get(path)
                    check(acc.get("type") == expected, "%s: output accessor %d has type %s, path %s needs %s" % (where, index, acc.get("type"), path, expected))
                    if path != ("weights",):
                        check(acc.get("count") == groups * keys, "%s: output accessor %d count is not groups * keys" % (where, index))
                    else:
                        check(acc.get("count", 0) % (groups * keys) == 0, "%s: weights accessor %d count is not a multiple of groups * keys" % (where, index))
            view = doc.get("bufferViews", [])[ext["bufferView"]]
            check("byteStride" not in view and "target" not in view, where + ": stream bufferView has byteStride/target")
    check(uses > 0, "spec: no example uses EXT_tdct_compression on an animation")


def decode_track_vector(directory, name, what):
    """Decodes <name>.tdct with the reference decoder, compares with <name>.f32; returns the stream bytes."""
    import struct
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import reference_decoder as ref
    with open(os.path.join(directory, name + ".tdct"), "rb") as f:
        stream = f.read()
    with open(os.path.join(directory, name + ".f32"), "rb") as f:
        expected = f.read()
    try:
        _, out = ref.decode_tracks(stream)
    except ref.Reject as e:
        check(False, "reference decoder from the spec: %s rejected (%s)" % (what, e))
        return stream
    got = b"".join(struct.pack("<f", v) for track in out for v in track)
    if not check(got == expected, "reference decoder from the spec: %s decodes to different bits" % what):
        n = min(len(got), len(expected)) // 4
        first = next((i for i in range(n) if got[4 * i:4 * i + 4] != expected[4 * i:4 * i + 4]), n)
        print("  %s: first differing float: %d of %d (%d expected)" % (what, first, len(got) // 4, len(expected) // 4))
    return stream


def check_golden_tracks(root):
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import reference_decoder as ref
    stream = decode_track_vector(os.path.join(root, "tests", "codec", "golden"), "golden_v1_0_tracks", "golden track stream")
    # Block lengths other than 4, CUBICSPLINE quaternions, random coefficients (tests/spec/vectors/README.md).
    decode_track_vector(os.path.join(root, "tests", "spec", "vectors"), "tracks_blocks", "tests/spec/vectors/tracks_blocks")
    # A broken copy must be rejected: the CRC (one flipped payload bit), then the header.
    broken = bytearray(stream)
    broken[30] ^= 0x10
    for data, code, what in ((bytes(broken), "CORRUPT", "a flipped payload bit"), (stream[:23], "TRUNCATED", "a 23-byte prefix"),
                             (stream[:6] + b"\x00" + stream[7:], "UNSUPPORTED", "stream_type 0")):
        try:
            ref.decode_tracks(data)
            check(False, "reference decoder: %s is not rejected" % what)
        except ref.TrackReject as e:
            check(e.code == code, "reference decoder: %s gives %s, the spec says %s" % (what, e.code, code))


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")
    spec_dir = os.path.join("extension_spec", "EXT_tdct_compression")
    schema_name = "mesh.primitive.EXT_tdct_compression.schema.json"
    spec = read(root, spec_dir, "README.md")
    schema = json.loads(read(root, spec_dir, "schema", schema_name))
    animation_schema_name = "animation.EXT_tdct_compression.schema.json"
    animation_schema = json.loads(read(root, spec_dir, "schema", animation_schema_name))
    constants = cpp_constants(read(root, "src", "decoder", "tdct_format.h"))
    coder = cpp_constants(read(root, "src", "decoder", "range_coder.h"))
    coder.update(cpp_constants(read(root, "src", "decoder", "tdct_syntax.h")))

    check(len(constants) >= 20, "tdct_format.h: only %d constants found; has its layout changed?" % len(constants))
    track_format_h = read(root, "src", "decoder", "tdct_track_format.h")
    track_constants = cpp_constants(track_format_h)
    check(len(track_constants) >= 15, "tdct_track_format.h: only %d constants found; has its layout changed?" % len(track_constants))
    check(not set(track_constants) & set(constants), "tdct_track_format.h redefines a constant of tdct_format.h")
    check_layouts(spec, constants, read(root, "src", "decoder", "tdct_header.cpp"))
    check_track_layout(spec, track_constants, read(root, "src", "decoder", "tdct_tracks.cpp"))
    check_constants(spec, dict(constants, **coder, **track_constants))
    check_track_models(spec, track_format_h)
    check_schema_file(schema, schema_name, ["bufferView", "channels", "frameTargets"])
    check_schema_file(animation_schema, animation_schema_name, ["bufferView", "accessors"])
    check_example(spec, schema)
    check_animation_example(spec, animation_schema)
    check_golden_decode(root)
    check_golden_tracks(root)

    for f in FAILURES:
        print("FAIL:", f)
    print("%d constants, 8 record layouts, %d track models, 2 schemas and example JSON, golden mesh and track decodes from the spec: %s"
          % (len(constants) + len(coder) + len(track_constants), len(track_model_names(track_format_h)), "FAILED" if FAILURES else "ok"))
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Seeds for the fuzz targets, made from the real files.

    fuzz/make_seeds.py OUT [DATA]

writes OUT/<target>/<name> for every target. DATA is ../shared/data (the
SPlisHSPlasH and splashsurf outputs, see its README). Real frames hold
thousands of particles; a fuzzer mutates small inputs much faster, so each
real file is cut down to a dozen particles *in its own layout* (the same
header, attributes, types, cells and trailer as the simulator wrote) and
also kept as its first few KB. Formats ../shared/data has no files of
(.vtu, .ply, .csv) are written here from those particles in every encoding
the readers know. `fuzz/run.sh --seed` merges the seeds into
fuzz/corpus/ with `cargo fuzz cmin`.
"""

import base64
import gzip
import os
import re
import shutil
import struct
import subprocess
import sys
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KEEP = 12  # particles kept per cut-down file


def put(out, target, name, data):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


# --- BGEO ------------------------------------------------------------------

def bgeo_cut(plain, keep=KEEP):
    """Classic BGEO v5 with only the first `keep` points (partio's layout)."""
    assert plain[:5] == b"BgeoV"
    head = list(struct.unpack(">9i", plain[5:41]))
    n, nattr = head[1], head[5]
    pos = 41
    words = 4
    attrs = []
    for _ in range(nattr):
        (ln,) = struct.unpack(">H", plain[pos:pos + 2])
        name = plain[pos + 2:pos + 2 + ln].decode()
        pos += 2 + ln
        comps, ty = struct.unpack(">Hi", plain[pos:pos + 6])
        pos += 6
        if ty == 4:
            (cnt,) = struct.unpack(">i", plain[pos:pos + 4])
            pos += 4
            for _ in range(cnt):
                (sl,) = struct.unpack(">H", plain[pos:pos + 2])
                pos += 2 + sl
        else:
            pos += 4 * comps
        attrs.append((name, comps, ty))
        words += comps
    header_end = pos
    rec = 4 * words
    body = plain[pos:pos + rec * keep]
    rest = plain[pos + rec * n:]
    head[1] = min(keep, n)
    out = b"BgeoV" + struct.pack(">9i", *head) + plain[41:header_end] + body + rest
    return out, attrs, plain[pos:pos + rec * keep], rec


def points_of_bgeo(plain, keep=KEEP):
    """(positions, {name: (comps, is_int, values)}) of the first points."""
    cut, attrs, body, rec = bgeo_cut(plain, keep)
    pts, data = [], {a[0]: (a[1], a[2] == 1, []) for a in attrs}
    for i in range(len(body) // rec):
        r = body[i * rec:(i + 1) * rec]
        x, y, z, _w = struct.unpack(">4f", r[:16])
        pts.append((x, y, z))
        w = 16
        for name, comps, ty in attrs:
            fmt = ">%d%s" % (comps, "i" if ty == 1 else "f")
            data[name][2].append(struct.unpack(fmt, r[w:w + 4 * comps]))
            w += 4 * comps
    return pts, data


# --- legacy VTK ------------------------------------------------------------

VTK_SIZE = {"float": 4, "double": 8, "int": 4, "unsigned_int": 4, "char": 1,
            "unsigned_char": 1, "short": 2, "unsigned_short": 2, "long": 8,
            "vtktypeint64": 8, "vtkidtype": 8}
VTK_FMT = {"float": "f", "double": "d", "int": "i", "unsigned_int": "I",
           "char": "b", "unsigned_char": "B", "short": "h", "unsigned_short": "H",
           "long": "q", "vtktypeint64": "q", "vtkidtype": "q"}


def vtk_cut(data, keep=KEEP):
    """A BINARY legacy VTK file (SPlisHSPlasH's layout) with `keep` points,
    and the same in ASCII."""
    lines = data.split(b"\n", 3)
    binary, ascii_ = [b"\n".join(lines[:3]) + b"\n"], [b"\n".join(lines[:2]) + b"\nASCII\n"]
    pos = len(lines[0]) + len(lines[1]) + len(lines[2]) + 3
    n = None
    field_left = 0

    def block(count, ty, per_line):
        nonlocal pos
        size = VTK_SIZE[ty.lower()]
        raw = data[pos:pos + count * size]
        pos += count * size
        if data[pos:pos + 1] == b"\n":
            pos += 1
        return raw, size

    def emit(raw_all, ty, total, kept_values, comps):
        size = VTK_SIZE[ty.lower()]
        raw = raw_all[:kept_values * size]
        binary.append(raw + b"\n")
        vals = struct.unpack(">%d%s" % (kept_values, VTK_FMT[ty.lower()]), raw)
        rows = [" ".join(repr(v) for v in vals[i:i + comps]) for i in range(0, len(vals), comps)]
        ascii_.append(("\n".join(rows) + "\n").encode())

    while pos < len(data):
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if pos >= len(data):
            break
        end = data.index(b"\n", pos)
        line = data[pos:end].decode()
        pos = end + 1
        t = line.split()
        kw = t[0].upper()
        if field_left > 0:
            name, comps, tuples, ty = t[0], int(t[1]), int(t[2]), t[3]
            raw, _ = block(comps * tuples, ty, comps)
            k = min(keep, tuples)
            hdr = ("%s %d %d %s\n" % (name, comps, k, ty)).encode()
            binary.append(hdr)
            ascii_.append(hdr)
            emit(raw, ty, tuples, comps * k, comps)
            field_left -= 1
            continue
        if kw == "DATASET":
            binary.append((line + "\n").encode())
            ascii_.append((line + "\n").encode())
        elif kw == "POINTS":
            n = int(t[1])
            raw, _ = block(3 * n, t[2], 3)
            hdr = ("POINTS %d %s\n" % (min(keep, n), t[2])).encode()
            binary.append(hdr)
            ascii_.append(hdr)
            emit(raw, t[2], n, 3 * min(keep, n), 3)
        elif kw in ("CELLS", "VERTICES"):
            cells, size = int(t[1]), int(t[2])
            raw, _ = block(size, "int", 1)
            k = min(keep, cells)
            per = size // max(cells, 1)
            vals = struct.unpack(">%di" % size, raw)
            kept = vals[:per * k]
            hdr = ("%s %d %d\n" % (t[0], k, per * k)).encode()
            binary.append(hdr + struct.pack(">%di" % len(kept), *kept) + b"\n")
            ascii_.append(hdr + (" ".join(map(str, kept)) + "\n").encode())
        elif kw == "CELL_TYPES":
            cells = int(t[1])
            raw, _ = block(cells, "int", 1)
            k = min(keep, cells)
            hdr = ("CELL_TYPES %d\n" % k).encode()
            binary.append(hdr)
            ascii_.append(hdr)
            emit(raw, "int", cells, k, 1)
        elif kw == "POINT_DATA":
            hdr = ("POINT_DATA %d\n" % min(keep, n)).encode()
            binary.append(hdr)
            ascii_.append(hdr)
        elif kw == "SCALARS":
            comps = int(t[3]) if len(t) > 3 else 1
            binary.append((line + "\n").encode())
            ascii_.append((line + "\n").encode())
            save = pos
            end = data.index(b"\n", pos)
            nxt = data[pos:end].decode(errors="replace")
            if nxt.upper().startswith("LOOKUP_TABLE"):
                pos = end + 1
                binary.append((nxt + "\n").encode())
                ascii_.append((nxt + "\n").encode())
            else:
                pos = save
            raw, _ = block(comps * n, t[2], comps)
            emit(raw, t[2], n, comps * min(keep, n), comps)
        elif kw in ("VECTORS", "NORMALS"):
            raw, _ = block(3 * n, t[2], 3)
            binary.append((line + "\n").encode())
            ascii_.append((line + "\n").encode())
            emit(raw, t[2], n, 3 * min(keep, n), 3)
        elif kw == "FIELD":
            field_left = int(t[2])
            binary.append((line + "\n").encode())
            ascii_.append((line + "\n").encode())
        else:
            raise ValueError("unexpected VTK section " + line)
    return b"".join(binary), b"".join(ascii_)


# --- formats ../shared/data has no files of -------------------------------

def vtu_variants(pts, attrs):
    """VTK XML files of these particles in every encoding the reader knows."""
    n = len(pts)
    flat = [c for p in pts for c in p]
    arrays = [("Points", "Float32", 3, flat)]
    for name, (comps, is_int, vals) in attrs.items():
        arrays.append((name, "Int32" if is_int else "Float32", comps, [c for v in vals for c in v]))

    def ascii_doc():
        s = ['<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">\n'
             '<UnstructuredGrid>\n<Piece NumberOfPoints="%d" NumberOfCells="0">\n' % n]
        for i, (name, ty, comps, vals) in enumerate(arrays):
            if i == 0:
                s.append("<Points>\n")
            elif i == 1:
                s.append("<PointData>\n")
            s.append('<DataArray type="%s" Name="%s" NumberOfComponents="%d" format="ascii">\n%s\n</DataArray>\n'
                     % (ty, name, comps, " ".join(repr(v) for v in vals)))
            if i == 0:
                s.append("</Points>\n")
        s.append("</PointData>\n<Cells>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n")
        return "".join(s).encode()

    def packed(ty, vals, endian="<"):
        return struct.pack(endian + "%d%s" % (len(vals), "i" if ty == "Int32" else "f"), *vals)

    def encoded(raw, header, compressed, endian):
        h = endian + header
        if not compressed:
            return struct.pack(h, len(raw)) + raw
        z = zlib.compress(raw)
        return struct.pack(endian + header * 4, 1, len(raw), len(raw), len(z)) + z

    def binary_doc(kind, header="I", compressed=False, endian="<", b64=True, polydata=False):
        order = "LittleEndian" if endian == "<" else "BigEndian"
        typ = "PolyData" if polydata else "UnstructuredGrid"
        attrs_ = ' header_type="UInt64"' if header == "Q" else ""
        if compressed:
            attrs_ += ' compressor="vtkZLibDataCompressor"'
        s = ['<?xml version="1.0"?>\n<VTKFile type="%s" version="1.0" byte_order="%s"%s>\n<%s>\n'
             '<Piece NumberOfPoints="%d">\n' % (typ, order, attrs_, typ, n)]
        tail, offset = b"", 0
        for i, (name, ty, comps, vals) in enumerate(arrays):
            blob = encoded(packed(ty, vals, endian), header, compressed, endian)
            if i == 0:
                s.append("<Points>\n")
            elif i == 1:
                s.append("<PointData>\n")
            if kind == "binary":
                s.append('<DataArray type="%s" Name="%s" NumberOfComponents="%d" format="binary">\n%s\n</DataArray>\n'
                         % (ty, name, comps, base64.b64encode(blob).decode()))
            else:
                piece = base64.b64encode(blob) if b64 else blob
                s.append('<DataArray type="%s" Name="%s" NumberOfComponents="%d" format="appended" offset="%d"/>\n'
                         % (ty, name, comps, offset))
                tail += piece
                offset += len(piece)
            if i == 0:
                s.append("</Points>\n")
        s.append("</PointData>\n</Piece>\n</%s>\n" % typ)
        out = "".join(s).encode()
        if kind == "appended":
            out += b'<AppendedData encoding="%s">\n_' % (b"base64" if b64 else b"raw") + tail + b"\n</AppendedData>\n"
        return out + b"</VTKFile>\n"

    yield "ascii.vtu", ascii_doc()
    yield "binary.vtu", binary_doc("binary")
    yield "binary-zlib.vtu", binary_doc("binary", compressed=True)
    yield "binary-u64-bigendian.vtu", binary_doc("binary", header="Q", endian=">")
    yield "appended-raw.vtu", binary_doc("appended", b64=False)
    yield "appended-raw-zlib.vtp", binary_doc("appended", b64=False, compressed=True, polydata=True)
    yield "appended-base64.vtu", binary_doc("appended", b64=True)


def ply_variants(pts, attrs):
    n = len(pts)
    props = [("x", "float"), ("y", "float"), ("z", "float")]
    rows = [list(p) for p in pts]
    for name, (comps, is_int, vals) in attrs.items():
        ty = "int" if is_int else "float"
        names = ["vx", "vy", "vz"] if name == "velocity" and comps == 3 else (
            [name] if comps == 1 else ["%s_%d" % (name, c) for c in range(comps)])
        props += [(nm, ty) for nm in names]
        for r, v in zip(rows, vals):
            r.extend(v)

    def header(fmt):
        h = "ply\nformat %s 1.0\ncomment from ../shared/data\nelement vertex %d\n" % (fmt, n)
        h += "".join("property %s %s\n" % (t, nm) for nm, t in props)
        h += "element face 0\nproperty list uchar int vertex_indices\nend_header\n"
        return h.encode()

    yield "ascii.ply", header("ascii") + "".join(
        " ".join(str(int(v)) if t == "int" else repr(v) for v, (_, t) in zip(r, props)) + "\n"
        for r in rows).encode()
    for fmt, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
        body = b"".join(struct.pack(e + "".join("i" if t == "int" else "f" for _, t in props), *r) for r in rows)
        yield fmt + ".ply", header(fmt) + body


def text_variants(pts, attrs):
    cols = ["x", "y", "z"]
    rows = [list(p) for p in pts]
    for name, (comps, is_int, vals) in attrs.items():
        cols += ["vx", "vy", "vz"] if name == "velocity" and comps == 3 else (
            [name] if comps == 1 else ["%s_%d" % (name, c) for c in range(comps)])
        for r, v in zip(rows, vals):
            r.extend(v)

    def fmt(v):
        return str(v) if isinstance(v, int) else repr(v)

    yield "comma.csv", (",".join(cols) + "\n" + "".join(",".join(map(fmt, r)) + "\n" for r in rows)).encode()
    yield "space-commented.txt", ("# " + " ".join(cols) + "\n" + "".join(" ".join(map(fmt, r)) + "\n" for r in rows)).encode()
    yield "semicolon.dat", (";".join(cols) + "\r\n" + "".join(";".join(map(fmt, r)) + "\r\n" for r in rows)).encode()


def main():
    out = sys.argv[1]
    data = sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "..", "shared", "data")
    shutil.rmtree(out, ignore_errors=True)
    splish = os.path.join(data, "splishsplash")
    scenes = sorted(d for d in os.listdir(splish) if os.path.isdir(os.path.join(splish, d, "partio")))

    # Readers: cut-down real files, and each real file's first KB.
    bgeos = [os.path.join(splish, s, "partio", "ParticleData_Fluid_2.bgeo") for s in scenes]
    bgeos += [os.path.join(data, "splashsurf", f) for f in sorted(os.listdir(os.path.join(data, "splashsurf")))
              if f.endswith(".bgeo")]
    bgeos += [os.path.join(ROOT, "assets", "samples", "falling-block-2d", "ParticleData_Fluid_1.bgeo")]
    samples = []
    for path in bgeos:
        tag = os.path.basename(os.path.dirname(os.path.dirname(path))) + "-" + os.path.basename(path)
        plain = gzip.decompress(open(path, "rb").read())
        cut = bgeo_cut(plain)[0]
        put(out, "reader_bgeo", tag + ".12.gz", gzip.compress(cut))
        put(out, "reader_bgeo", tag + ".12.plain", cut)
        put(out, "reader_bgeo", tag + ".head", plain[:1024])
        samples.append((tag, points_of_bgeo(plain)))
    vtks = [os.path.join(splish, s, "vtk", f) for s in scenes if os.path.isdir(os.path.join(splish, s, "vtk"))
            for f in sorted(os.listdir(os.path.join(splish, s, "vtk")))[:1]]
    vtks += [os.path.join(data, "splashsurf", f) for f in sorted(os.listdir(os.path.join(data, "splashsurf")))
             if f.endswith(".vtk")][:2]
    for path in vtks:
        tag = os.path.basename(os.path.dirname(os.path.dirname(path))) + "-" + os.path.basename(path)
        raw = open(path, "rb").read()
        binary, ascii_ = vtk_cut(raw)
        put(out, "reader_vtk", tag + ".12-binary", binary)
        put(out, "reader_vtk", tag + ".12-ascii", ascii_)
        put(out, "reader_vtk", tag + ".head", raw[:1024])
    # The reader's other sections, in the 5.1 layout.
    put(out, "reader_vtk", "sections-5.1-ascii.vtk",
        "# vtk DataFile Version 5.1\nall sections\nASCII\nDATASET POLYDATA\nPOINTS 3 double\n0 0 0 1 0 0 0 1 0\n"
        "VERTICES 4 3\nOFFSETS vtktypeint64\n0 1 2 3\nCONNECTIVITY vtktypeint64\n0 1 2\n"
        "METADATA\nINFORMATION 0\n\nPOINT_DATA 3\nSCALARS density float 1\nLOOKUP_TABLE default\n1000 1001 999\n"
        "NORMALS n float\n0 0 1 0 0 1 0 0 1\nTEXTURE_COORDINATES uv 2 float\n0 0 1 0 0 1\n"
        "TENSORS t float\n" + "1 0 0 0 1 0 0 0 1\n" * 3 + "COLOR_SCALARS c 3\n1 0 0 0 1 0 0 0 1\n"
        "LOOKUP_TABLE lut 1\n0 0 0 1\nCELL_DATA 0\n")
    for tag, (pts, attrs) in samples[:3] + samples[-1:]:
        for name, body in vtu_variants(pts, attrs):
            put(out, "reader_vtu", tag + "." + name, body)
        for name, body in ply_variants(pts, attrs):
            put(out, "reader_ply", tag + "." + name, body)
        for name, body in text_variants(pts, attrs):
            put(out, "reader_text", tag + "." + name, body)
    tag, (pts, attrs) = samples[0]
    half = len(pts) // 2
    a = list(vtu_variants(pts[:half], {}))[0][1].decode()
    b = list(vtu_variants(pts[half:], {}))[0][1].decode()
    piece_b = b[b.index("<Piece"):b.index("</Piece>") + len("</Piece>\n")]
    put(out, "reader_vtu", "two-pieces.vtu", a.replace("</Piece>\n", "</Piece>\n" + piece_b, 1))

    # Presets: the shipped ones.
    for f in sorted(os.listdir(os.path.join(ROOT, "presets"))):
        put(out, "preset", f, open(os.path.join(ROOT, "presets", f), "rb").read())

    # scene.json: SPlisHSPlasH's own and the shipped scene files.
    for s in sorted(os.listdir(splish)):
        p = os.path.join(splish, s, "scene.json")
        if os.path.isfile(p):
            put(out, "scene_json", s + ".json", open(p, "rb").read())
    for f in sorted(os.listdir(os.path.join(ROOT, "assets", "scenes"))):
        put(out, "scene_json", "assets-" + f, open(os.path.join(ROOT, "assets", "scenes", f), "rb").read())

    # Sequence discovery: the first line is what is opened, the others the files.
    frames = lambda fmt, ks: "".join(fmt % k + "\n" for k in ks)
    put(out, "discover", "splishsplash-folder", "\nscene.json\n" + frames("partio/ParticleData_Fluid_%d.bgeo", [1, 2, 3, 10, 11])
        + frames("vtk/ParticleData_Fluid_%d.vtk", [1, 30, 61]))
    put(out, "discover", "braces-pattern", "partio/ParticleData_Fluid_{}.bgeo\n" + frames("partio/ParticleData_Fluid_%d.bgeo", [1, 2, 4]))
    put(out, "discover", "hash-pattern", "frame_####.vtk\n" + frames("frame_%04d.vtk", [7, 8, 9]) + "frame_12345.vtk\nframe_42.vtk\n")
    put(out, "discover", "printf-pattern", "f_%03d.ply\n" + frames("f_%03d.ply", [0, 1, 5]) + "f_%d.ply\n")
    put(out, "discover", "mixed-folder", "\n" + frames("a_%d.csv", [1, 2]) + frames("b_%d.csv", [1, 2, 3]) + "notes.md\nsub/c_1.csv\n")
    put(out, "discover", "single-file", "particles.xyz\nparticles.xyz\n")

    # State files of the farm step: `kanagawa state` on the shipped sample
    # and on a three-particle sequence.
    exe = os.environ.get("KANAGAWA")
    if exe:
        tmp = os.path.join(out, "..", "state-tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        os.makedirs(os.path.join(tmp, "tiny"))
        for k in range(3):
            with open(os.path.join(tmp, "tiny", "p_%d.csv" % (k + 1)), "w") as f:
                f.write("x,y,id\n0,%g,1\n0.05,%g,2\n0.1,0,3\n" % (0.01 * k, 0.02 * k))
        for name, src, preset in (("tiny.state", os.path.join(tmp, "tiny"), "wave-2d"),
                                  ("falling-block-2d.state", os.path.join(ROOT, "assets", "samples", "falling-block-2d"),
                                   "bubbles-2d")):
            dst = os.path.join(tmp, name)
            subprocess.run([exe, "state", src, "--preset", preset, "--radius", "0.025", "--out", dst],
                           check=True, stdout=subprocess.DEVNULL)
            put(out, "state_file", name, open(dst, "rb").read())
        shutil.rmtree(tmp)
    else:
        print("note: set KANAGAWA=path/to/kanagawa for state file seeds", file=sys.stderr)


if __name__ == "__main__":
    main()

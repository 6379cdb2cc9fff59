#!/usr/bin/env python3
"""Zone mask round trip (issue #19): a mask written by the web UI loads into the grid Nav2 gives.

1. node runs the UI's own writer (web/js/zone_files.js, via tests/web/zones_write.mjs) on a fixed
   set of drawn zones: zones.yaml + PNG masks + YAMLs, and zones.json (the zones as drawn).
2. This file's own reader applies nav2_map_server's loadMapFromFile rules (map_io.cpp: shade =
   mean of R, G, B (+ alpha in trinary), occ = 1 - shade or shade if negate; trinary / scale /
   raw) to those files: an implementation independent of safenav's C++ and of the JS writer.
3. It also rasterises zones.json itself (cell centres, even-odd rule, keepout max / speed min):
   the Nav2 grid must equal the zones as drawn.
4. safenav's loader (zone_mask_dump, maps::ZoneSet::load) must give the same grids.
5. Beyond the UI's files: random PGM and PNG masks in every mode, negate and threshold, read by
   (2) and (4), must agree cell for cell.

usage: zones_roundtrip_test.py NODE ZONE_MASK_DUMP SOURCE_DIR
"""

import json
import os
import random
import struct
import subprocess
import sys
import tempfile
import zlib


# ---- image reading (independent of OpenCV) ------------------------------------------------
def read_pgm(data):
    """P5 (binary grey, maxval <= 255): [(grey,)] rows top first, maxval."""
    tokens, i = [], 2
    assert data[:2] == b"P5"
    while len(tokens) < 3:
        while data[i:i + 1].isspace():
            i += 1
        if data[i:i + 1] == b"#":
            while data[i:i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        j = i
        while not data[j:j + 1].isspace():
            j += 1
        tokens.append(int(data[i:j]))
        i = j
    i += 1  # one whitespace byte after maxval
    w, h, maxval = tokens
    assert maxval <= 255
    rows = [[(data[i + r * w + c],) for c in range(w)] for r in range(h)]
    return rows, maxval


def read_png(data):
    """8-bit PNG, grey / grey+alpha / RGB / RGBA, any filter: rows of channel tuples, 255."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, idat, width = 8, b"", None
    while at < len(data):
        (n,) = struct.unpack(">I", data[at:at + 4])
        kind, body = data[at + 4:at + 8], data[at + 8:at + 8 + n]
        assert zlib.crc32(data[at + 4:at + 8 + n]) == struct.unpack(">I", data[at + 8 + n:at + 12 + n])[0]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (0, 2, 4, 6)
        elif kind == b"IDAT":
            idat += body
        at += 12 + n
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for r in range(height):
        f = raw[r * (stride + 1)]
        line = bytearray(raw[r * (stride + 1) + 1:(r + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - channels] if x >= channels else 0
            b = prev[x]
            c = prev[x - channels] if x >= channels else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[c * channels:(c + 1) * channels]) for c in range(width)])
        prev = line
    return rows, 255


def read_flat_yaml(path):
    out = {}
    for line in open(path):
        line = line.split("#")[0].strip()
        if ":" in line:
            k, v = line.split(":", 1)
            out[k.strip()] = v.strip()
    return out


# ---- nav2_map_server's rules ----------------------------------------------------------------
def nav2_grid(yaml_path):
    meta = read_flat_yaml(yaml_path)
    image = os.path.join(os.path.dirname(yaml_path), meta["image"])
    data = open(image, "rb").read()
    rows, full = read_pgm(data) if data[:2] == b"P5" else read_png(data)
    mode = meta.get("mode", "trinary")
    negate = meta["negate"].lower() in ("1", "true")
    occ_th, free_th = float(meta["occupied_thresh"]), float(meta["free_thresh"])
    h, w = len(rows), len(rows[0])
    grid = [0] * (w * h)
    for y in range(h):
        for x in range(w):
            px = rows[y][x]
            alpha = px[-1] if len(px) in (2, 4) else full
            colour = px[:-1] if len(px) in (2, 4) else px
            rgb = [colour[0]] * 3 if len(colour) == 1 else list(colour)
            if mode == "trinary" and len(px) in (2, 4):
                rgb.append(alpha)
            shade = sum(rgb) / len(rgb) / full
            occ = shade if negate else 1.0 - shade
            if mode == "trinary":
                v = 100 if occ_th < occ else 0 if occ < free_th else -1
            elif mode == "scale":
                if alpha != full:
                    v = -1
                elif occ_th < occ:
                    v = 100
                elif occ < free_th:
                    v = 0
                else:
                    v = int(round_half_even_safe((occ - free_th) / (occ_th - free_th) * 100.0))
            else:
                p = round(shade * 255)
                v = p if 0 <= p <= 100 else -1
            grid[w * (h - y - 1) + x] = v
    origin = [float(t) for t in meta["origin"].strip("[]").split(",")]
    return {"width": w, "height": h, "resolution": float(meta["resolution"]), "origin": origin[:2],
            "values": grid}


def round_half_even_safe(x):
    # std::rint rounds halves to even (default rounding mode); Python's round() does the same.
    return round(x)


# ---- the zones as drawn -----------------------------------------------------------------------
def inside(x, y, poly):
    c = False
    j = len(poly) - 1
    for i in range(len(poly)):
        xi, yi = poly[i]
        xj, yj = poly[j]
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
            c = not c
        j = i
    return c


def drawn_grid(zones, grid, kind):
    w, h, r = grid["width"], grid["height"], grid["resolution"]
    ox, oy = grid["origin"][0], grid["origin"][1]
    out = [0] * (w * h)
    for z in zones:
        if z["kind"] != kind:
            continue
        pts = z["points"]
        if z["shape"] == "rect":
            (x0, y0), (x1, y1) = pts
            pts = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
        v = round(z["value"] / 0.01) if kind == "speed" else round(z["value"])
        v = max(1, min(100, v))
        for row in range(h):
            for col in range(w):
                if inside(ox + (col + 0.5) * r, oy + (row + 0.5) * r, pts):
                    i = row * w + col
                    out[i] = v if out[i] == 0 else (max if kind == "keepout" else min)(out[i], v)
    return out


def dump(tool, zones_yaml):
    return json.loads(subprocess.run([tool, zones_yaml], check=True, capture_output=True,
                                     text=True).stdout)["masks"]


def compare(name, a, b):
    assert len(a) == len(b), f"{name}: {len(a)} vs {len(b)} cells"
    bad = [i for i in range(len(a)) if a[i] != b[i]]
    assert not bad, f"{name}: {len(bad)} cells differ, first at {bad[0]}: {a[bad[0]]} vs {b[bad[0]]}"


def write_png(path, rows, channels):
    colour = {1: 0, 2: 4, 3: 2, 4: 6}[channels]
    raw = b"".join(b"\x00" + bytes(v for px in row for v in px) for row in rows)
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    ihdr = struct.pack(">IIBBBBB", len(rows[0]), len(rows), 8, colour, 0, 0, 0)
    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) +
                           chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def main():
    node, tool, source = sys.argv[1:4]
    with tempfile.TemporaryDirectory() as tmp:
        # 1-4: the UI's files.
        subprocess.run([node, os.path.join(source, "tests/web/zones_write.mjs"), tmp], check=True)
        drawn = json.load(open(os.path.join(tmp, "zones.json")))
        ours = dump(tool, os.path.join(tmp, "zones.yaml"))
        assert [m["type"] for m in ours] == [0, 2], ours
        for kind, mine in zip(("keepout", "speed"), ours):
            nav2 = nav2_grid(os.path.join(tmp, f"{kind}_mask.yaml"))
            expected = drawn_grid(drawn["zones"], drawn["grid"], kind)
            assert sum(1 for v in expected if v) > 100, f"{kind}: the test zones cover nothing"
            compare(f"{kind}: Nav2's reading vs the zones as drawn", nav2["values"], expected)
            compare(f"{kind}: safenav's loader vs Nav2's reading", mine["values"], nav2["values"])
            for key in ("width", "height", "resolution"):
                assert mine[key] == nav2[key] == drawn["grid"][key], (key, mine[key], nav2[key])
            for k in range(2):
                assert abs(mine["origin"][k] - nav2["origin"][k]) < 1e-9
                assert abs(nav2["origin"][k] - drawn["grid"]["origin"][k]) < 1e-9
        print(f"UI masks: keepout and speed grids agree ({len(ours[0]['values'])} cells each)")

        # 5: random masks in every mode.
        rng = random.Random(19)
        cases = 0
        for case in range(24):
            w, h = rng.randint(1, 23), rng.randint(1, 17)
            mode = ["trinary", "scale", "raw"][case % 3]
            negate = rng.randint(0, 1)
            free = round(rng.uniform(0.0, 0.5), 3)
            occ = round(rng.uniform(free + 0.01, 1.0), 3)
            channels = [1, 1, 2, 3, 4][case % 5]
            rows = [[tuple(rng.choice([0, 1, 50, 99, 100, 101, 128, 200, 254, 255, rng.randint(0, 255)])
                           for _ in range(channels)) for _ in range(w)] for _ in range(h)]
            if channels in (2, 4) and rng.random() < 0.5:  # mostly opaque, some transparent
                rows = [[px[:-1] + ((255,) if rng.random() < 0.7 else (px[-1],)) for px in row] for row in rows]
            d = os.path.join(tmp, f"case{case}")
            os.mkdir(d)
            if channels == 1 and case % 2 == 0:
                image = "m.pgm"
                open(os.path.join(d, image), "wb").write(
                    b"P5\n# random\n%d %d\n255\n" % (w, h) + bytes(px[0] for row in rows for px in row))
            else:
                image = "m.png"
                write_png(os.path.join(d, image), rows, channels)
            open(os.path.join(d, "m.yaml"), "w").write(
                f"image: {image}\nmode: {mode}\nresolution: 0.1\norigin: [1.5, -2.0, 0.0]\n"
                f"negate: {negate}\noccupied_thresh: {occ}\nfree_thresh: {free}\n")
            open(os.path.join(d, "zones.yaml"), "w").write(
                "filters:\n  - {type: 1, base: 0.0, multiplier: 1.0, yaml_filename: m.yaml}\n")
            mine = dump(tool, os.path.join(d, "zones.yaml"))[0]
            nav2 = nav2_grid(os.path.join(d, "m.yaml"))
            compare(f"case {case} ({mode}, negate {negate}, {channels} channels, {image})",
                    mine["values"], nav2["values"])
            cases += 1
        print(f"random masks: {cases} cases agree")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes the kept malformed corpus, tests/data/malformed/<format>/, from the
built tools and a few byte edits (issue 11). Run once by hand, not by the
tests; the files are committed. usage: make_corpus.py BIN_DIR DATA_DIR"""
import os, shutil, struct, subprocess, sys, tempfile, zlib

bin_dir, data = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
out = os.path.join(data, "malformed")
env = dict(os.environ, PATH=bin_dir + ":" + os.environ["PATH"], LC_ALL="C")
work = tempfile.mkdtemp()


def run(*cmd):
    subprocess.run(cmd, cwd=work, env=env, check=True, stdout=subprocess.DEVNULL)


def put(fmt, name, data_bytes):
    folder = os.path.join(out, fmt)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data_bytes if isinstance(data_bytes, bytes) else data_bytes.encode())


def read(name):
    with open(os.path.join(work, name), "rb") as f:
        return f.read()


# ---- companions of the edits: a small terrain, a cloud, a map
run("terrain-make", "-q", "-k", "uneven", "--size", "4,4", "-r", "0.05", "--mesh-resolution", "0.2",
    "--texture-resolution", "0.05", "--seed", "1", "-o", "t")
with open(os.path.join(work, "path.csv"), "w") as f:
    f.write("x_m,y_m,z_m,yaw_rad\n2,2,0,0\n")
run("cam-sim", "-q", "t", "--fast", "--path", "path.csv", "--width", "48", "--height", "36",
    "--encoding", "ascii", "-o", "cloud.pcd")
run("oct-insert", "-q", "-r", "0.2", "cloud.pcd", "-o", "map.ot")

# ---- ot: OctoMap maps
# One leaf in the last voxel of the addressable cube (key 65535 on every
# axis): 16 inner nodes each with child 7, then the leaf. Insertion never makes
# it (it stays a voxel inside); a file may hold it, and columns() crashed on it.
leaf = struct.pack("<f", 2.0)
tree = (leaf + b"\x80") * 16 + leaf + b"\x00"
put("ot", "valid-corner-leaf.ot", b"# Octomap OcTree file\nid OcTree\nsize 17\nres 0.1\ndata\n" + tree)
m = read("map.ot")
head, sep, tree = m.partition(b"\ndata\n")
put("ot", "id-with-junk.ot", m.replace(b"\nid OcTree\n", b"\nid OcTree junk\n"))
put("ot", "frame-origin-four-numbers.ot", m.replace(b"frame_origin 0 0 0", b"frame_origin 1 2 3 4"))
put("ot", "frame-origin-twice.ot", m.replace(b"# auvsurvey frame_origin 0 0 0\n",
                                             b"# auvsurvey frame_origin 0 0 0\n# auvsurvey frame_origin 5 5 5\n"))
put("ot", "frame-origin-1e300.ot", m.replace(b"frame_origin 0 0 0", b"frame_origin 1e300 0 0"))
put("ot", "trailing-garbage.ot", m + b"garbage after the tree\n")
put("ot", "second-tree.ot", m + tree)
put("ot", "size-twice.ot", m.replace(b"\nsize ", b"\nsize 1\nsize ", 1))
os.makedirs(os.path.join(out, "ot", "seeds"), exist_ok=True)
put("ot/seeds", "map.ot", m)

# ---- pcd: point clouds
fields = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
rows = "1 1 0.1\n2 2 0.2\n"
put("pcd", "ascii-declared-binary.pcd",
    read("cloud.pcd").replace(b"DATA ascii", b"DATA binary"))
put("pcd", "no-points.pcd", fields + "COUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 2 2 3 1 0 0 0\nDATA ascii\n" + rows)
put("pcd", "no-count.pcd", fields + "WIDTH 2\nHEIGHT 1\nVIEWPOINT 2 2 3 1 0 0 0\nPOINTS 2\nDATA ascii\n" + rows)
put("pcd", "no-height.pcd", fields + "COUNT 1 1 1\nWIDTH 2\nVIEWPOINT 2 2 3 1 0 0 0\nPOINTS 2\nDATA ascii\n" + rows)
put("pcd", "width-twice.pcd",
    fields + "COUNT 1 1 1\nWIDTH 2\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 2 2 3 1 0 0 0\nPOINTS 2\nDATA ascii\n" + rows)
put("pcd", "trailing-bytes.pcd",
    (fields + "COUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 2 2 3 1 0 0 0\nPOINTS 1\nDATA binary\n").encode()
    + struct.pack("<3f", 1, 1, 0.1) + b"extra")
put("pcd", "cut-last-row.pcd",
    fields + "COUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 2 2 3 1 0 0 0\nPOINTS 2\nDATA ascii\n1 1 0.1\n2 2 0.2")
os.makedirs(os.path.join(out, "pcd", "seeds"), exist_ok=True)
put("pcd/seeds", "cloud.pcd", read("cloud.pcd"))
put("pcd/seeds", "patch-b.pcd", open(os.path.join(data, "patch-b.pcd"), "rb").read())

# ---- mesh: OFF, PLY, OBJ
quad_v = "0 0 0\n4 0 0\n4 4 0.1\n0 4 0\n"
put("mesh", "off-one-face-fewer.off", "OFF\n4 1 0\n" + quad_v + "3 0 1 2\n3 0 2 3\n")
put("mesh", "coff-without-colours.off", "COFF\n4 2 0\n" + quad_v + "3 0 1 2\n3 0 2 3\n")
put("mesh", "ply-float-indices.ply",
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 2\nproperty list uchar float vertex_indices\nend_header\n" + quad_v + "3 0 1 2\n3 0 2 3\n")
put("mesh", "obj-bad-texture-index.obj", "v 0 0 0\nv 4 0 0\nv 4 4 0.1\nv 0 4 0\nf 1/abc 2 3\nf 1 3 4\n")
# One vertex 15,600 km north: the extent alone once cost 8.5 GB (mesh-eval) or 2.5 GB (terrain-make).
put("mesh", "far-vertex.off", "OFF\n5 3 0\n" + quad_v + "2 1.56e7 0\n3 0 1 2\n3 0 2 3\n3 2 4 3\n")
put("mesh", "vertex-1e7.off", "OFF\n5 3 0\n" + quad_v + "1e7 2 0\n3 0 1 2\n3 0 2 3\n3 1 4 2\n")
os.makedirs(os.path.join(out, "mesh", "seeds"), exist_ok=True)
put("mesh/seeds", "terrain.ply", read("t.ply"))
put("mesh/seeds", "quad.off", "OFF\n4 2 0\n" + quad_v + "3 0 1 2\n3 0 2 3\n")
put("mesh/seeds", "quad.obj", "v 0 0 0\nv 4 0 0\nv 4 4 0.1\nv 0 4 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 3 4\n")


# ---- dem: GeoTIFF edits of t.tif
def tiff_entries(b):
    order = "<" if b[:2] == b"II" else ">"
    ifd = struct.unpack(order + "I", b[4:8])[0]
    n = struct.unpack(order + "H", b[ifd:ifd + 2])[0]
    entries = {}
    for k in range(n):
        at = ifd + 2 + 12 * k
        tag, typ, count = struct.unpack(order + "HHI", b[at:at + 8])
        entries[tag] = (at, typ, count)
    return order, ifd, entries


def set_short_or_long(b, tag, value):
    order, _, e = tiff_entries(b)
    at, typ, count = e[tag]
    b = bytearray(b)
    if typ == 3:
        b[at + 8:at + 10] = struct.pack(order + "H", value)
    else:
        b[at + 8:at + 12] = struct.pack(order + "I", value)
    return bytes(b)


dem = read("t.tif")
order, ifd, e = tiff_entries(dem)
put("dem", "width-65535.tif", set_short_or_long(dem, 256, 65535))
put("dem", "height-big.tif", set_short_or_long(dem, 257, 65535 if e[257][1] == 3 else 100000))
b = bytearray(dem)
at, typ, count = e[33550]  # ModelPixelScaleTag: a count of 0 left the pixel size at 1 m
b[at + 4:at + 8] = struct.pack(order + "I", 0)
put("dem", "pixel-scale-count-0.tif", bytes(b))
b = bytearray(dem)
b[ifd + 2 + 12 * 1 + 2] ^= 0x40  # the type of the second IFD entry
b[ifd + 2 + 12 * 3 + 4] ^= 0x10  # the count of the fourth
put("dem", "ifd-flips.tif", bytes(b))
# A height of 3e38 m: a finite float that once made Embree abort cam-sim.
with open(os.path.join(work, "tall.off"), "w") as f:
    f.write("OFF\n4 2 0\n0 0 0\n4 0 0\n4 4 3e38\n0 4 0\n3 0 1 2\n3 0 2 3\n")
run("terrain-make", "-q", "tall.off", "-r", "0.5", "--texture-resolution", "0.5", "-o", "tall")
put("dem", "height-3e38.tif", read("tall.tif"))
os.makedirs(os.path.join(out, "dem", "seeds"), exist_ok=True)
put("dem/seeds", "terrain.tif", dem)

# ---- poses and paths (CSV)
pose_head = "x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad,s_m\n"
good = "2,2,3,3.141592653589793,0,0,0\n"
for name, row in [("z-nan", "2,2,nan,3.14,0,0,0"), ("s-minus-inf", "2,2,3,3.14,0,0,-inf"),
                  ("x-1e308", "1e308,2,3,3.14,0,0,0"), ("x-2-63", "9223372036854775808,2,3,3.14,0,0,0"),
                  ("y-1e308", "2,1e308,3,3.14,0,0,0"), ("z-1e308", "2,2,1e308,3.14,0,0,0"),
                  ("roll-1e400", "2,2,3,-1e400,0,0,0"), ("pitch-nan", "2,2,3,3.14,nan,0,0")]:
    put("poses", name + ".csv", pose_head + good + row + "\n")
os.makedirs(os.path.join(out, "poses", "seeds"), exist_ok=True)
put("poses/seeds", "poses.csv", pose_head + good + "2.5,2,3,3.141592653589793,0,0.5,0.5\n")
path_head = "x_m,y_m,z_m,yaw_rad,s_m\n"
for name, row in [("z-nan", "2,2,nan,0,1"), ("s-minus-inf", "2,2,3,0,-inf"), ("x-1e308", "1e308,2,3,0,1"),
                  ("yaw-inf", "2,2,3,inf,1")]:
    put("path", name + ".csv", path_head + "1,1,3,0,0\n" + row + "\n")
os.makedirs(os.path.join(out, "path", "seeds"), exist_ok=True)
put("path/seeds", "path.csv", path_head + "1,1,3,0,0\n2,2,3,0.7,1.414\n3,2,3,0,2.414\n")

# ---- soundings (sonar2oct's CSV)
sound_head = "ping_id,time_s,sensor_x_m,sensor_y_m,sensor_z_m,x_m,y_m,z_m\n"
put("soundings", "sounding-1e300.csv", sound_head + "0,0,0,0,10,0,0,0\n0,0,0,0,10,1e300,0,0\n")
put("soundings", "sensor-1e300.csv", sound_head + "0,0,1e300,0,10,0,0,0\n")
os.makedirs(os.path.join(out, "soundings", "seeds"), exist_ok=True)
put("soundings/seeds", "soundings.csv",
    sound_head + "".join("0,0,2,2,10,%g,%g,%g\n" % (1 + 0.1 * i, 2, 0.05 * (i % 3)) for i in range(30)))

# ---- calibration
calib = open(os.path.join(data, "stereo-small", "calibration.yml")).read()
for name, value in [("nan", ".nan"), ("abc", "abc"), ("0", "0"), ("inf", ".inf"), ("1e400", "1e400"), ("empty", "")]:
    put("calibration", "yaml-width-%s.yml" % name,
        "\n".join(("image_width: " + value) if l.startswith("image_width:") else l for l in calib.split("\n")))
run("stereo2cloud", os.path.join(data, "stereo-small", "left.png"), os.path.join(data, "stereo-small", "right.png"),
    "-c", os.path.join(data, "stereo-small", "calibration.yml"), "--rectified", "-o", "c.pcd")
xml = ('<?xml version="1.0"?>\n<opencv_storage>\n<image_width>%s</image_width>\n<image_height>96</image_height>\n'
       '<P1 type_id="opencv-matrix"><rows>3</rows><cols>4</cols><dt>d</dt><data>100 0 64 0 0 100 48 0 0 0 1 0</data></P1>\n'
       '<P2 type_id="opencv-matrix"><rows>3</rows><cols>4</cols><dt>d</dt><data>100 0 64 -12 0 100 48 0 0 0 1 0</data></P2>\n'
       '<R1 type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt><data>1 0 0 0 1 0 0 0 1</data></R1>\n'
       '<R2 type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt><data>1 0 0 0 1 0 0 0 1</data></R2>\n'
       '</opencv_storage>\n')
for name, value in [("nan", ".nan"), ("abc", "abc"), ("0", "0"), ("1e400", "1e400"), ("empty", "")]:
    put("calibration", "xml-width-%s.xml" % name, xml % value)
put("calibration", "middlebury-width-0.txt",
    "cam0=[100 0 64; 0 100 48; 0 0 1]\ncam1=[100 0 64; 0 100 48; 0 0 1]\ndoffs=0\nbaseline=120\nwidth=0\nheight=96\nndisp=32\n")
put("calibration", "xml-nested-50000.xml",
    '<?xml version="1.0"?>\n<opencv_storage>\n' + "<a>" * 50000 + "</a>" * 50000 + "\n</opencv_storage>\n")
os.makedirs(os.path.join(out, "calibration", "seeds"), exist_ok=True)
put("calibration/seeds", "calibration.yml", calib)
put("calibration/seeds", "calibration.xml", xml % "128")


# ---- image: a PNG header claiming 16000 x 16000 (2.3 GB decoded)
def chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xffffffff)


png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 16000, 16000, 8, 2, 0, 0, 0))
       + chunk(b"IDAT", zlib.compress(b"\0" * (1 + 3 * 16000) * 64)) + chunk(b"IEND", b""))
put("image", "png-16000-square.png", png)
os.makedirs(os.path.join(out, "image", "seeds"), exist_ok=True)
put("image/seeds", "left.png", open(os.path.join(data, "stereo-small", "left.png"), "rb").read())

# ---- pairs: a pair table whose second row is bad
pairs_head = "left_image,right_image,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n"
put("pairs", "second-row-missing-image.csv", pairs_head + "left.png,right.png,2,2,1.5,3.14,0,0\nnone.png,right.png,2,2,1.5,3.14,0,0\n")
put("pairs", "second-row-nan.csv", pairs_head + "left.png,right.png,2,2,1.5,3.14,0,0\nleft.png,right.png,2,nan,1.5,3.14,0,0\n")
os.makedirs(os.path.join(out, "pairs", "seeds"), exist_ok=True)
put("pairs/seeds", "pairs.csv", pairs_head + "left.png,right.png,2,2,1.5,3.141592653589793,0,0\n")

# ---- imagelist (stereo-calib)
put("imagelist", "xml-nested-50000.xml",
    '<?xml version="1.0"?>\n<opencv_storage>\n<imagelist>' + "<a>" * 50000 + "</a>" * 50000 + "</imagelist>\n</opencv_storage>\n")
put("imagelist", "yaml-nested-100000.yml", "%YAML:1.0\nimagelist: " + "[" * 100000 + "\n")
os.makedirs(os.path.join(out, "imagelist", "seeds"), exist_ok=True)
put("imagelist/seeds", "list.xml", '<?xml version="1.0"?>\n<opencv_storage>\n<imagelist>\n"left.png"\n"right.png"\n</imagelist>\n</opencv_storage>\n')
shutil.rmtree(work)

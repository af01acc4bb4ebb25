#!/usr/bin/python3
"""Makes tests/corpus/damaged/: small valid inputs made by flamectl, and damaged copies of them.

Usage: tests/corpus/make_damaged.py FLAMECTL [OUT]   (OUT defaults to tests/corpus/damaged)

Each damaged file is one of the classes of docs/reliability.md (issue #17): files that contradict
themselves, cut short, sizes beyond any camera, paths leading out of their folder, unreadable
images, bad series and LUTs. cases.json (written by hand, beside this script) says what each
flamectl command given such a file must answer; tests/cli/damaged_corpus_test.cpp runs them all
under ASan in scripts/test. Run this again only to change the corpus: the files are committed.
"""
import json
import os
import shutil
import subprocess
import sys


def run(*args):
    subprocess.run([FLAMECTL, "--quiet", *args], check=True)


def copy(src, dst):
    (shutil.copytree if os.path.isdir(src) else shutil.copyfile)(src, dst)


def edit_json(path, change):
    with open(path) as f:
        doc = json.load(f)
    change(doc)
    with open(path, "w") as f:
        json.dump(doc, f, indent=2, sort_keys=True)
        f.write("\n")


def cut(path, fraction):
    size = os.path.getsize(path)
    with open(path, "r+b") as f:
        f.truncate(int(size * fraction))


def png(path, width, height, value, noise=False):
    """A grey 8-bit PNG of one value (or of noise, which does not compress)."""
    import random
    import struct
    import zlib
    rnd = random.Random(7)
    raw = b"".join(b"\0" + (bytes(rnd.randrange(256) for _ in range(width)) if noise else bytes([value]) * width)
                   for _ in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def write(path, text):
    with open(path, "w") as f:
        f.write(text)


FLAMECTL = os.path.abspath(sys.argv[1])
out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "damaged")
if os.path.exists(out):
    shutil.rmtree(out)
os.makedirs(out)
os.chdir(out)
work = "lab"
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)

# The valid pieces: a 48x48 recording and its video, a master dark, a selection, a model.
run("fixtures", "generate", "--kind", "steady", "--size", "48x48", "--frames", "24", "--deflate",
    "--out", "base.flrec", "--video", work + "/base.mp4")
run("fixtures", "generate", "--kind", "dark", "--size", "48x48", "--frames", "8", "--deflate",
    "--out", work + "/d.flrec")
run("dark", "--source", work + "/d.flrec", "--frames", "8", "--out", "base.fldark")
run("curate", "--in", "base.flrec", "--dark", "base.fldark", "--length", "10", "--out", "base.sel.json")
run("fit", "--in", "base.flrec", "--selection", "base.sel.json", "--dark", "base.fldark",
    "--grid", "32", "--ne", "3", "--out", "good.flmodel")

# Recordings that contradict themselves, are cut short, or state impossible sizes.
copy("base.flrec", "empty-jsonl.flrec")
write("empty-jsonl.flrec/frames.jsonl", "")
copy("base.flrec", "received-below-written.flrec")
edit_json("received-below-written.flrec/recording.json", lambda d: d.update(frames_received=3))
copy("base.flrec", "roi-not-the-size.flrec")
edit_json("roi-not-the-size.flrec/recording.json", lambda d: d.update(roi=[0, 0, 40, 40]))
copy("base.flrec", "huge-size.flrec")
edit_json("huge-size.flrec/recording.json", lambda d: d.update(width=65535, height=65535))
copy("base.flrec", "garbage-json.flrec")
write("garbage-json.flrec/recording.json", '{"format_version": 1, "width": 48, "height"')
copy("base.flrec", "version-9.flrec")
edit_json("version-9.flrec/recording.json", lambda d: d.update(format_version=9))
copy("base.flrec", "pages-cut.flrec")
cut("pages-cut.flrec/frames.tif", 0.5)
copy("base.flrec", "jsonl-garbage.flrec")
with open("jsonl-garbage.flrec/frames.jsonl") as f:
    lines = f.readlines()
lines[5] = '{"frame_id": "five", "index": 5}\n'
write("jsonl-garbage.flrec/frames.jsonl", "".join(lines))

# Videos cut short: with the index in front (it still announces every frame) at 60 % of its bytes,
# and with the index at the end (as FFmpeg writes it by default) at a third.
subprocess.run(["ffmpeg", "-v", "error", "-i", work + "/base.mp4", "-c", "copy", "-movflags", "+faststart",
                "cut-index-in-front.mp4"], check=True)
cut("cut-index-in-front.mp4", 0.6)
shutil.copyfile(work + "/base.mp4", "cut-index-at-end.mp4")
cut("cut-index-at-end.mp4", 0.33)

# Image folders: names that differ only in leading zeros; one PNG cut short; a text file as PNG.
os.makedirs("ambiguous-names")
for name, value in (("f1.png", 10), ("f2.png", 20), ("f01.png", 30)):
    png("ambiguous-names/" + name, 48, 48, value)
os.makedirs("png-cut")
for i in range(4):
    png("png-cut/frame_%02d.png" % i, 48, 48, 40 * (i + 1))
cut("png-cut/frame_02.png", 0.5)
os.makedirs("png-not-png")
for i in range(3):
    png("png-not-png/frame_%02d.png" % i, 48, 48, 40 * (i + 1))
write("png-not-png/frame_03.png", "a note saved under a PNG name\n")

# Masks: a text file, another size than the frames, cut short, and not a PNG at all.
write("mask-text.png", "not an image\n")
png("mask-small.png", 20, 20, 255)
png("mask-cut.png", 48, 48, 255, noise=True)
cut("mask-cut.png", 0.4)
png("mask-zero.png", 48, 48, 0)
write("mask.bmp", "BM not really\n")

# Master darks: a header that disagrees with the pixels, cut short.
# (the header is edited in place, same length, so the TIFF's offsets stay true)
with open("base.fldark", "rb") as f:
    data = f.read()
assert data.count(b'"NAXIS2":48') == 1, "the dark's NAXIS2 header was not found"
with open("naxis-not-the-size.fldark", "wb") as f:
    f.write(data.replace(b'"NAXIS2":48', b'"NAXIS2":47'))
copy("base.fldark", "cut.fldark")
cut("cut.fldark", 0.6)

# Models: a version this build does not read, a missing mean, an impossible rate and size, a
# negative height, a dark path that leads out of the model folder, a misspelt format.
for name, change in (
    ("version-2.flmodel", lambda d: d.update(format_version=2)),
    ("fps-1e300.flmodel", lambda d: d.update(fps=1e300)),
    ("huge-frame.flmodel", lambda d: d["frame"].update(width=65535, height=65535)),
    ("negative-frames.flmodel", lambda d: d.update(frames=-3)),
    ("misspelt-format.flmodel", lambda d: d.update(format="flame-modle")),
    ("dark-outside.flmodel", lambda d: d["source"].update(dark="/etc/passwd")),
):
    copy("good.flmodel", name)
    edit_json(name + "/model.json", change)
copy("good.flmodel", "missing-mean.flmodel")
os.remove("missing-mean.flmodel/mean.tif")
copy("good.flmodel", "negative-height.flmodel")
with open("negative-height.flmodel/params.csv") as f:
    rows = f.read().split("\n")
cells = rows[3].split(",")
cells[1] = "-4.5"
rows[3] = ",".join(cells)
write("negative-height.flmodel/params.csv", "\n".join(rows))

# Selections: not JSON, and one naming another recording's frames.
write("garbage.sel.json", '{"format": "flame-selection", "frames": [')
copy("base.sel.json", "beyond-the-recording.sel.json")
edit_json("beyond-the-recording.sel.json", lambda d: d["selected"].update(first_index=100, last_index=140))

# Series: a NaN, a constant column, a ragged row, a header only.
with open("good.flmodel/params.csv") as f:
    series = f.read().strip().split("\n")
write("nan.csv", "\n".join(series[:4] + [series[4].replace(series[4].split(",")[2], "nan", 1)] + series[5:]) + "\n")
write("constant.csv", "a,b\n" + "".join("1,%d\n" % (i * i % 7) for i in range(30)))
write("ragged.csv", "a,b,c\n1,2,3\n4,5\n6,7,8\n")
write("header-only.csv", series[0] + "\n")

# Colour LUTs: a row short of its three numbers, values past 255.
write("short-row.lut", "# position r g b\n0 0 0 0\n0.5 10 20\n1 255 255 255\n")
write("over-255.lut", "0 0 0 0\n0.5 300 0 0\n1 255 255 255\n")
write("positions-backwards.lut", "0 0 0 0\n0.7 10 10 10\n0.3 20 20 20\n1 255 255 255\n")

# A folder that is not a recording, given as an output with --overwrite.
os.makedirs("notes.flrec/sub")
write("notes.flrec/notes.txt", "lab notes, not a recording\n")
write("notes.flrec/sub/data.bin", "\x00\x01\x02")

shutil.rmtree(work)
print("wrote", out)

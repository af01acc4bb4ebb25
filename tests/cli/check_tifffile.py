#!/usr/bin/python3
"""Reads a .flrec's frames.tif with tifffile page by page and compares it with a reference stack.

usage: check_tifffile.py RECORDING.flrec REFERENCE.tif
Prints 'pages N identical' and exits 0 when every page equals the reference bit for bit.
"""
import json
import sys

import numpy as np
import tifffile

rec, ref = sys.argv[1], sys.argv[2]
with tifffile.TiffFile(rec + "/frames.tif") as t, tifffile.TiffFile(ref) as r:
    if not t.is_bigtiff:
        sys.exit("frames.tif is not BigTIFF")
    if len(t.pages) != len(r.pages):
        sys.exit(f"page count {len(t.pages)} != reference {len(r.pages)}")
    for i, (p, q) in enumerate(zip(t.pages, r.pages)):
        a, b = p.asarray(), q.asarray()
        if a.dtype != np.uint16 or a.shape != b.shape or not np.array_equal(a, b.astype(np.uint16)):
            sys.exit(f"page {i} differs")
lines = [json.loads(l) for l in open(rec + "/frames.jsonl")]
if len(lines) != len(r.pages) or [l["index"] for l in lines] != list(range(len(lines))):
    sys.exit("frames.jsonl does not list the pages in order")
print(f"pages {len(lines)} identical")

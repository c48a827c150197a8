"""Writes a broken teach model file to stdout, from a good one (tests/bad_inputs/cases.tsv).

Usage: model_fixture.py MODE GOOD.safetensors
  truncated   the first 100000 bytes
  bad-json    one byte of the JSON header replaced, so it no longer parses
  shape-lie   the first tensor's shape doubled, its data_offsets left as they were
  dtype-lie   the first tensor's dtype claimed as F16
  offsets-lie the first tensor's end offset moved past the end of the file
  encoder     __metadata__ names another text encoder (same width)
  old-pt      a zip archive, as teach 0.1's LibTorch model.pt files are
Standard library only (run with Debian's /usr/bin/python3).
"""
import io
import json
import struct
import sys
import zipfile

mode, path = sys.argv[1], sys.argv[2]
data = open(path, "rb").read()
n = struct.unpack("<Q", data[:8])[0]
header = json.loads(data[8:8 + n])
body = data[8 + n:]
first = next(k for k in header if k != "__metadata__")


def emit(h):
    text = json.dumps(h, separators=(",", ":")).encode()
    text += b" " * ((8 - (8 + len(text)) % 8) % 8)
    sys.stdout.buffer.write(struct.pack("<Q", len(text)) + text + body)


if mode == "truncated":
    sys.stdout.buffer.write(data[:100000])
elif mode == "bad-json":
    sys.stdout.buffer.write(data[:8] + b"!" + data[9:])
elif mode == "shape-lie":
    header[first]["shape"] = [d * 2 for d in header[first]["shape"]]
    emit(header)
elif mode == "dtype-lie":
    header[first]["dtype"] = "F16"
    emit(header)
elif mode == "offsets-lie":
    header[first]["data_offsets"][1] = len(body) + 4
    emit(header)
elif mode == "encoder":
    header["__metadata__"]["text_encoder"] = json.dumps({"name": "distilbert", "package": "distilbert-base-uncased", "dim": 512})
    emit(header)
elif mode == "old-pt":
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("archive/data.pkl", b"\x80\x02}q\x00.")
    sys.stdout.buffer.write(buf.getvalue())
else:
    sys.exit("unknown mode " + mode)

"""Checks what tools/plot/report.py wrote (used by plot_test.sh).

    check_output.py OUT_DIR STEM...

Every STEM.png is a PNG (signature, IHDR chunk, sane size), every STEM.svg
parses as XML with an <svg> root, index.html is well-formed (it is written
as XHTML-compatible HTML, so it parses as XML), references every figure
(an <img> of the PNG and a link to the SVG), every file it references
exists, and nothing it references is outside the directory or on the
network. No temporary file is left behind. Prints what is wrong and exits 1.
"""

import os
import re
import struct
import sys
import xml.etree.ElementTree as ET

SVG_NS = "{http://www.w3.org/2000/svg}"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

problems = []


def problem(text):
    problems.append(text)


def check_png(path):
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        return problem(f"{path}: cannot read: {e}")
    if len(data) < 2000:
        problem(f"{path}: only {len(data)} bytes")
    if not data.startswith(PNG_SIGNATURE):
        return problem(f"{path}: no PNG signature")
    length, kind = struct.unpack(">I4s", data[8:16])
    if kind != b"IHDR" or length != 13:
        return problem(f"{path}: first chunk is not IHDR")
    width, height = struct.unpack(">II", data[16:24])
    if not (300 <= width <= 5000 and 200 <= height <= 5000):
        problem(f"{path}: unexpected size {width}x{height}")
    if not data.endswith(b"IEND\xaeB`\x82"):
        problem(f"{path}: no IEND chunk at the end (truncated?)")


def check_svg(path):
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        return problem(f"{path}: not valid XML: {e}")
    if root.tag != SVG_NS + "svg":
        problem(f"{path}: root element is {root.tag}, not svg")
    if os.path.getsize(path) < 2000:
        problem(f"{path}: only {os.path.getsize(path)} bytes")
    if not any(el.tag == SVG_NS + "text" or el.tag == SVG_NS + "path" for el in root.iter()):
        problem(f"{path}: draws nothing")


def check_html(out_dir, stems):
    path = os.path.join(out_dir, "index.html")
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as e:
        return problem(f"{path}: cannot read: {e}")
    if not text.startswith("<!DOCTYPE html>"):
        problem(f"{path}: does not start with <!DOCTYPE html>")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        return problem(f"{path}: not well-formed: {e}")
    if root.tag != "html":
        problem(f"{path}: root element is {root.tag}")
    if root.find("head/title") is None or not (root.find("head/title").text or "").strip():
        problem(f"{path}: no title")
    images = [el.get("src") for el in root.iter("img")]
    links = [el.get("href") for el in root.iter("a")]
    for stem in stems:
        if f"{stem}.png" not in images:
            problem(f"{path}: no <img src=\"{stem}.png\">")
        if f"{stem}.svg" not in links:
            problem(f"{path}: no link to {stem}.svg")
    for ref in images + links + [el.get("href") for el in root.iter("link")] + [
            el.get("src") for el in root.iter("script")]:
        if ref is None:
            continue
        if re.match(r"^[a-z]+:", ref) or ref.startswith("/") or ".." in ref.split("/"):
            problem(f"{path}: reference {ref!r} is not a file next to index.html")
        elif not os.path.isfile(os.path.join(out_dir, ref)):
            problem(f"{path}: references {ref!r}, which does not exist")
    if re.search(r"https?://", text.replace("http://www.w3.org/", "")):
        problem(f"{path}: mentions a network address")
    if root.find(".//table") is None:
        problem(f"{path}: no results table")


def main():
    out_dir, stems = sys.argv[1], sys.argv[2:]
    for stem in stems:
        check_png(os.path.join(out_dir, f"{stem}.png"))
        check_svg(os.path.join(out_dir, f"{stem}.svg"))
    check_html(out_dir, stems)
    leftovers = [n for n in os.listdir(out_dir) if n.endswith(".tmp")]
    if leftovers:
        problem(f"{out_dir}: temporary files left behind: {', '.join(leftovers)}")
    for text in problems:
        print(f"check_output: {text}", file=sys.stderr)
    if problems:
        return 1
    print(f"check_output: {out_dir}: {len(stems)} figures (PNG + SVG) and index.html are fine")
    return 0


if __name__ == "__main__":
    sys.exit(main())

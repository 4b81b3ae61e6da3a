#!/usr/bin/env python3
"""Builds the two small fallback fonts the app installs after egui's defaults, so that every
symbol it shows (∈ ‖ χ̃ ⪰ 𝔄 → ▸ …) renders on every machine, in the browser and in the
headless UI tests alike. They are subsets of DejaVu Sans and DejaVu Math TeX Gyre (Debian's
fonts-dejavu-core, Bitstream Vera / DejaVu licence, see assets/fonts/LICENSE-DejaVu.txt):

    apt-get install fonts-dejavu-core && pip install fonttools
    python3 scripts/make_symbol_fonts.py

Re-run it when new symbols appear in the app's or the core's strings.
"""
import glob
import pathlib
import re

from fontTools import subset
from fontTools.ttLib import TTFont

ROOT = pathlib.Path(__file__).resolve().parent.parent
SANS = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"
MATH = "/usr/share/fonts/truetype/dejavu/DejaVuMathTeXGyre.ttf"

chars = set()
for path in glob.glob(str(ROOT / "src/**/*.rs"), recursive=True) + glob.glob(str(ROOT / "crates/sporadic-core/src/**/*.rs"), recursive=True) + glob.glob(str(ROOT / "assets/**/*.md"), recursive=True):
    for line in open(path, encoding="utf-8"):
        for s in re.findall(r'"([^"]*)"', line):
            chars |= {c for c in s if ord(c) > 127}
# The mathematics window shows docs/*.md whole.
for path in glob.glob(str(ROOT / "docs/*.md")):
    chars |= {c for c in open(path, encoding="utf-8").read() if ord(c) > 127}
# Greek, sub/superscripts, arrows and the usual operators, whether used today or not.
chars |= {chr(c) for c in list(range(0x391, 0x3CA)) + list(range(0x2070, 0x209D)) + list(range(0x2190, 0x21A0))}
chars |= set("∈∉∑∏√∞≈≠≤≥±×÷−∂∇⊗⊕‖⪯⪰·…✓✗✔✘⚠▸▾◂▴•°▶◀■●○↻↺")


def build(source, out, wanted, hinting=True):
    font = TTFont(source)
    cmap = set()
    for t in font["cmap"].tables:
        cmap |= set(t.cmap.keys())
    have = sorted(c for c in wanted if ord(c) in cmap)
    options = subset.Options()
    options.layout_features = ["*"]
    options.name_IDs = ["*"]
    # egui rasterizes outlines without hinting: the text fonts drop their hints.
    options.hinting = hinting
    sub = subset.Subsetter(options)
    sub.populate(unicodes=[ord(c) for c in have])
    sub.subset(font)
    font.save(out)
    return set(have)


# The text fonts of the web build: egui's own Ubuntu Light and Hack (from the
# epaint_default_fonts crate, Ubuntu Font Licence and the Hack licence, copied beside them),
# cut to what the app can show. The web build does without egui's `default_fonts`
# (0.67 MB of fonts in every download), the desktop and the UI tests use the same subsets.
EGUI_FONTS = sorted(glob.glob(str(pathlib.Path.home() / ".cargo/registry/src/*/epaint_default_fonts-0.37.0/fonts")))[-1]
text_chars = {chr(c) for c in range(0x20, 0x7F)} | {chr(c) for c in range(0xA0, 0x180)} | chars
for path in glob.glob(str(ROOT / "docs/*.md")):
    text_chars |= set(open(path, encoding="utf-8").read()) - {"\n"}
build(f"{EGUI_FONTS}/Ubuntu-Light.ttf", ROOT / "assets/fonts/text-sans.ttf", text_chars, False)
build(f"{EGUI_FONTS}/Hack-Regular.ttf", ROOT / "assets/fonts/text-mono.ttf", text_chars, False)

sans = build(SANS, ROOT / "assets/fonts/symbols-sans.ttf", chars)
math = build(MATH, ROOT / "assets/fonts/symbols-math.ttf", chars - sans)
missing = sorted(chars - sans - math)
print(f"sans: {len(sans)} glyphs, math: {len(math)} glyphs; not covered: {' '.join(missing) or 'none'}")

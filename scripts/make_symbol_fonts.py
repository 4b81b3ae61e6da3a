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
# Greek, sub/superscripts, arrows and the usual operators, whether used today or not.
chars |= {chr(c) for c in list(range(0x391, 0x3CA)) + list(range(0x2070, 0x209D)) + list(range(0x2190, 0x21A0))}
chars |= set("∈∉∑∏√∞≈≠≤≥±×÷−∂∇⊗⊕‖⪯⪰·…✓✗✔✘⚠▸▾◂▴•°▶◀■●○↻↺")


def build(source, out, wanted):
    font = TTFont(source)
    cmap = set()
    for t in font["cmap"].tables:
        cmap |= set(t.cmap.keys())
    have = sorted(c for c in wanted if ord(c) in cmap)
    options = subset.Options()
    options.layout_features = ["*"]
    options.name_IDs = ["*"]
    sub = subset.Subsetter(options)
    sub.populate(unicodes=[ord(c) for c in have])
    sub.subset(font)
    font.save(out)
    return set(have)


sans = build(SANS, ROOT / "assets/fonts/symbols-sans.ttf", chars)
math = build(MATH, ROOT / "assets/fonts/symbols-math.ttf", chars - sans)
missing = sorted(chars - sans - math)
print(f"sans: {len(sans)} glyphs, math: {len(math)} glyphs; not covered: {' '.join(missing) or 'none'}")

#!/usr/bin/env python3
"""Checks the files scripts/figures.sh writes: every expected figure is there as a valid PNG that matplotlib
decodes, of a plausible size, not blank (pixel variance, several colours, enough ink), with the colours of the
controllers it compares, and as a PDF. --self-test shows that each check can fail.

    check_images.py OUT_DIR [--so3] [--no-pdf]
    check_images.py --self-test WORK_DIR
Exit status 0 when every check passes; 1 with one line per failure otherwise.
"""
import os
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# The colours scripts/figures.py gives the controllers (docs/figures.md), as 0-255 RGB.
CONTROLLER_RGB = {"pid": (31, 119, 180), "lqr": (255, 127, 14), "hinf": (44, 160, 44), "smc": (214, 39, 40),
                  "so3": (148, 103, 189)}
FOUR = ["pid", "lqr", "hinf", "smc"]
# Every figure and the controllers whose colour it must show (None: not checked, e.g. maps coloured by class).
EXPECTED = {
    "fig05-s1-responses": FOUR,
    "fig06-d1-responses": FOUR,
    "fig08-d2-helix-3d": FOUR,
    "fig09-d2-responses": FOUR,
    "fig10-d2-lqr-control": ["lqr"],
    "fig11-d3-tilt": FOUR,
    "fig12-d3-excursion": FOUR,
    "fig13-d3-tilt-polar": FOUR,
    "fig14-d3-effort-saturation": FOUR,
    "fig15-d3-maps": None,
    "envelope-polar": FOUR,
    "convergence": None,
    "study-ecdf": None,
}
MIN_PIXELS_OF_A_COLOUR = 15
MAX_BYTES = 400 * 1024  # at the script's default dpi (docs/figures/ keeps them under 200 KB)


def check_png(path, colours):
    """The problems of one PNG file, as strings (empty when it passes)."""
    if not os.path.isfile(path):
        return [f"{path}: missing"]
    size = os.path.getsize(path)
    if size == 0:
        return [f"{path}: empty file"]
    with open(path, "rb") as f:
        if f.read(8) != PNG_SIGNATURE:
            return [f"{path}: no PNG signature"]
    try:
        img = mpimg.imread(path)
    except Exception as e:  # any decoder error is a failure
        return [f"{path}: matplotlib cannot decode it: {type(e).__name__}: {e}"]
    problems = []
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        return [f"{path}: not an RGB(A) image (shape {img.shape})"]
    h, w = img.shape[:2]
    if h < 200 or w < 300:
        problems.append(f"{path}: too small ({w}x{h} px)")
    if size > MAX_BYTES:
        problems.append(f"{path}: {size} bytes, more than {MAX_BYTES}")
    rgb = img[:, :, :3].astype(np.float64)
    if img.dtype != np.uint8 and rgb.max() <= 1.0:
        rgb = rgb * 255.0
    if rgb.var() < 50.0:  # a uniform image has 0; a sparse line plot on white has several hundred
        problems.append(f"{path}: blank (pixel variance {rgb.var():.3g})")
    q = np.round(rgb).astype(np.int64)
    codes = (q[:, :, 0] << 16) | (q[:, :, 1] << 8) | q[:, :, 2]
    distinct = np.unique(codes).size
    if distinct < 16:
        problems.append(f"{path}: only {distinct} colours")
    ink = np.mean(np.any(q < 200, axis=2))
    if ink < 0.01:
        problems.append(f"{path}: almost nothing drawn ({100 * ink:.2f} % of the pixels are not near white)")
    for name in colours or []:
        target = np.array(CONTROLLER_RGB[name], dtype=np.float64)
        n = int(np.sum(np.all(np.abs(rgb - target) <= 12.0, axis=2)))
        if n < MIN_PIXELS_OF_A_COLOUR:
            problems.append(f"{path}: the colour of {name} appears in {n} pixels (< {MIN_PIXELS_OF_A_COLOUR})")
    return problems


def check_pdf(path):
    if not os.path.isfile(path):
        return [f"{path}: missing"]
    with open(path, "rb") as f:
        head = f.read(5)
    if head != b"%PDF-" or os.path.getsize(path) < 1000:
        return [f"{path}: not a PDF"]
    return []


def check_dir(out, so3, pdf):
    problems = []
    for name, colours in EXPECTED.items():
        wanted = list(colours) if colours is not None else None
        if so3 and wanted is not None and name not in ("fig10-d2-lqr-control",):
            wanted.append("so3")
        problems += check_png(os.path.join(out, f"{name}.png"), wanted)
        if pdf:
            problems += check_pdf(os.path.join(out, f"{name}.pdf"))
    return problems


def self_test(work):
    """Each check rejects what it should: a missing file, an empty one, a non-PNG, a truncated PNG, a blank image,
    a two-colour image, an image without a controller's colour."""
    os.makedirs(work, exist_ok=True)
    cases = {}
    cases["missing"] = os.path.join(work, "missing.png")
    p = os.path.join(work, "empty.png")
    open(p, "wb").close()
    cases["empty"] = p
    p = os.path.join(work, "text.png")
    with open(p, "w") as f:
        f.write("not an image\n" * 100)
    cases["not png"] = p
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([0, 1, 2], [0, 1, 0], color="#1f77b4", linewidth=3)
    good = os.path.join(work, "good.png")
    fig.savefig(good, dpi=100)
    plt.close(fig)
    data = open(good, "rb").read()
    p = os.path.join(work, "truncated.png")
    with open(p, "wb") as f:
        f.write(data[: len(data) // 3])
    cases["truncated"] = p
    fig = plt.figure(figsize=(6, 4))
    p = os.path.join(work, "blank.png")
    fig.savefig(p, dpi=100)
    plt.close(fig)
    cases["blank"] = p
    img = np.ones((400, 600, 3))
    img[:, :300] = 0.0
    p = os.path.join(work, "two-colours.png")
    mpimg.imsave(p, img)
    cases["two colours"] = p
    failures = []
    for what, path in cases.items():
        if not check_png(path, None):
            failures.append(f"self-test: the {what} case was accepted ({path})")
    if check_png(good, ["pid"]):
        failures.append(f"self-test: a plot in PID's colour was rejected: {check_png(good, ['pid'])}")
    if not check_png(good, ["smc"]):
        failures.append("self-test: a plot without SMC's colour passed the SMC colour check")
    if not check_pdf(good):
        failures.append("self-test: a PNG passed as a PDF")
    return failures


def main(argv):
    if len(argv) == 2 and argv[0] == "--self-test":
        problems = self_test(argv[1])
        label = "self-test"
    else:
        args = [a for a in argv if not a.startswith("--")]
        if len(args) != 1:
            print(__doc__, file=sys.stderr)
            return 2
        problems = check_dir(args[0], "--so3" in argv, "--no-pdf" not in argv)
        label = f"{len(EXPECTED)} figures in {args[0]}"
    for p in problems:
        print(f"FAIL: {p}")
    print(f"check_images: {label}: {'ok' if not problems else f'{len(problems)} problems'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

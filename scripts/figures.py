#!/usr/bin/env python3
"""Draws the paper's Figures 5-15 and qtune's own figures from the JSON and CSV files qtune writes.

    python3 scripts/figures.py --data DATA_DIR --out OUT_DIR [--no-pdf] [--dpi N]

DATA_DIR is what scripts/figures.sh writes (it runs the qtune commands):
  responses/{s1,d1,d2}-SET.{json,csv}  qtune evaluate --params SET --scenario S --format json
                                       --trajectory F.csv --output-interval 0.01
  sweep/d3-SET.json                    qtune sweep --params SET --format json
  envelope/envelope-SET.json           qtune envelope --params SET --format json
  study-csv/{convergence,ecdf}.csv     qtune study export DIR --format csv (optional)
  reproduce.json                       qtune reproduce --out DIR (optional: the J of the published sets)
SET is pid-baseline (S1 and D1 only), pid-pso, lqr-pso, hinf-pso, smc-pso and, when present, so3-baseline.
Writes OUT_DIR/<figure>.png (and .pdf); see docs/figures.md. Errors: one line on stderr, exit status 1.
"""

import argparse
import csv
import io
import json
import math
import os
import sys

PROG = "figures"


class FigureError(Exception):
    """An input problem, reported as one line."""


def fail(message):
    print(f"{PROG}: {' '.join(str(message).split())}", file=sys.stderr)
    sys.exit(1)


try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401 (registers the 3-D projection)
    from PIL import Image  # a dependency of python3-matplotlib
except ImportError as e:  # pragma: no cover
    fail(f"cannot import matplotlib/numpy ({e}); Debian: apt-get install python3-matplotlib "
         "(scripts/install-deps.sh installs it)")

QUANTIZE_METHOD = getattr(getattr(Image, "Quantize", Image), "MEDIANCUT", 0)
NO_DITHER = getattr(getattr(Image, "Dither", Image), "NONE", 0)

# ---------------------------------------------------------------------------------------------------------------
# Style: one colour per controller in every figure; the baseline PID is PID's colour, dashed.

CONTROLLERS = {
    "pid": ("PID", "#1f77b4"),
    "lqr": ("LQR", "#ff7f0e"),
    "hinf": (r"H$_\infty$", "#2ca02c"),
    "smc": ("SMC", "#d62728"),
    "so3": ("SO3", "#9467bd"),
}
# Optimizers (convergence, ECDF) get colours of their own, none of them a controller's.
OPTIMIZER_COLOURS = ["#17becf", "#8c564b", "#e377c2", "#bcbd22", "#7f7f7f", "#000000", "#aec7e8", "#ffbb78"]
OPTIMIZER_FIXED = {"pso": "#17becf", "rcga": "#8c564b"}
# D3 classes (Sec. 2.8.3).
CLASS_ORDER = ["stable", "saturation_exceeded", "not_recovered", "rate_exceeded", "excursion_exceeded", "flipped",
               "invalid"]
CLASS_COLOURS = {
    "stable": "#c7e9c0",
    "saturation_exceeded": "#fdd0a2",
    "not_recovered": "#bcbddc",
    "rate_exceeded": "#fc9272",
    "excursion_exceeded": "#ef3b2c",
    "flipped": "#252525",
    "invalid": "#dd3497",
}
REFERENCE = dict(color="black", linestyle=":", linewidth=1.2)
WIND_SHADE = dict(color="#bdbdbd", alpha=0.35, linewidth=0)
LIMIT_LINE = dict(color="#525252", linestyle="--", linewidth=1.0)

PSO_SETS = ["pid-pso", "lqr-pso", "hinf-pso", "smc-pso"]
EXTRA_SETS = ["so3-baseline"]

plt.rcParams.update({
    "font.size": 9,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "lines.linewidth": 1.3,
    "savefig.bbox": "tight",
})


def controller_of(set_name, doc=None):
    c = doc.get("controller") if isinstance(doc, dict) else None
    if not c:
        c = set_name.split("-")[0]
    if c not in CONTROLLERS:
        raise FigureError(f"unknown controller '{c}' of parameter set {set_name}")
    return c


def set_label(set_name, doc=None):
    c = controller_of(set_name, doc)
    name = CONTROLLERS[c][0]
    if set_name.endswith("-baseline"):
        return f"{name} baseline"
    if set_name.endswith("-pso"):
        return f"{name}-PSO"
    return f"{name} ({set_name})"


def set_style(set_name, doc=None):
    c = controller_of(set_name, doc)
    style = dict(color=CONTROLLERS[c][1], label=set_label(set_name, doc))
    if set_name.endswith("-baseline") and c == "pid":
        style.update(linestyle="--", linewidth=1.1)
    return style


# ---------------------------------------------------------------------------------------------------------------
# Readers: every input is a file qtune wrote; every problem is a FigureError naming the file.

def read_json(path):
    if not os.path.isfile(path):
        raise FigureError(f"missing {path} (scripts/figures.sh writes it)")
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, UnicodeDecodeError) as e:
        raise FigureError(f"{path}: cannot read: {e}")
    except json.JSONDecodeError as e:
        raise FigureError(f"{path}: not valid JSON: {e}")


def number(value, where):
    """A finite or NaN float from a JSON value (null -> NaN)."""
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FigureError(f"{where}: expected a number, got {value!r}")
    return float(value)


def field(doc, key, where):
    if not isinstance(doc, dict) or key not in doc:
        raise FigureError(f"{where}: no '{key}'")
    return doc[key]


def read_csv(path, required):
    """The columns of a CSV file as float arrays; `required` must be among them."""
    if not os.path.isfile(path):
        raise FigureError(f"missing {path} (scripts/figures.sh writes it)")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise FigureError(f"{path}: cannot read: {e}")
    if len(rows) < 2:
        raise FigureError(f"{path}: no data rows")
    # "X [m]" is column X (qtune's trajectory CSVs put the unit in the header; older ones did not).
    header = [h.split(" [", 1)[0] for h in rows[0]]
    missing = [c for c in required if c not in header]
    if missing:
        raise FigureError(f"{path}: no column {missing[0]} (a CSV of an older qtune? rerun scripts/figures.sh)")
    index = {name: i for i, name in enumerate(header)}
    out = {}
    for name in required:
        i = index[name]
        values = np.empty(len(rows) - 1)
        for k, row in enumerate(rows[1:]):
            try:
                values[k] = float(row[i])
            except (IndexError, ValueError):
                raise FigureError(f"{path}: line {k + 2}: column {name} is not a number")
        out[name] = values
    return out


def read_text_csv(path, numeric, text, optional_text=()):
    """A CSV with text columns `text` (kept as strings) and numeric ones `numeric`; `optional_text` columns are
    kept when present (exports of older qtune versions lack them)."""
    if not os.path.isfile(path):
        raise FigureError(f"missing {path}")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames or []
            for c in list(numeric) + list(text):
                if c not in header:
                    raise FigureError(f"{path}: no column {c}")
            rows = []
            for k, row in enumerate(reader):
                r = {c: row[c] for c in text}
                for c in optional_text:
                    if c in header:
                        r[c] = row[c]
                for c in numeric:
                    try:
                        r[c] = float(row[c]) if row[c] not in ("", None) else math.nan
                    except (TypeError, ValueError):
                        raise FigureError(f"{path}: line {k + 2}: column {c} is not a number")
                rows.append(r)
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise FigureError(f"{path}: cannot read: {e}")
    if not rows:
        raise FigureError(f"{path}: no data rows")
    return rows


TRAJECTORY_COLUMNS = ["t", "X", "Y", "Z", "phi", "theta", "psi", "Xd", "Yd", "Zd", "psi_d", "Fw_x", "Fw_y", "Fw_z"]
INPUT_COLUMNS = ["U1", "U2", "U3", "U4", "U1_n", "U2_n", "U3_n", "U4_n"]


class Data:
    def __init__(self, root):
        if not os.path.isdir(root):
            raise FigureError(f"data directory {root} does not exist")
        self.root = root
        self.extra_sets = [s for s in EXTRA_SETS
                           if os.path.isfile(os.path.join(root, "sweep", f"d3-{s}.json"))]
        self.sets = PSO_SETS + self.extra_sets
        self._cache = {}

    def path(self, *parts):
        return os.path.join(self.root, *parts)

    def cached(self, key, load):
        if key not in self._cache:
            self._cache[key] = load()
        return self._cache[key]

    def preload(self):
        """Reads (and checks) every input before anything is drawn: a bad file fails fast, with nothing written."""
        for scenario in ("s1", "d1", "d2"):
            for set_name in (["pid-baseline"] if scenario != "d2" else []) + self.sets:
                self.response(scenario, set_name)
        self.response("d2", "lqr-pso", inputs=True)
        for set_name in self.sets:
            self.sweep(set_name)
            self.envelope(set_name)

    def response(self, scenario, set_name, inputs=False):
        return self.cached(("response", scenario, set_name, inputs),
                           lambda: self._response(scenario, set_name, inputs))

    def sweep(self, set_name):
        return self.cached(("sweep", set_name), lambda: self._sweep(set_name))

    def envelope(self, set_name):
        return self.cached(("envelope", set_name), lambda: self._envelope(set_name))

    def _response(self, scenario, set_name, inputs):
        where = self.path("responses", f"{scenario}-{set_name}.json")
        doc = read_json(where)
        if field(doc, "scenario", where) != scenario:
            raise FigureError(f"{where}: scenario is {doc['scenario']!r}, expected {scenario!r}")
        columns = TRAJECTORY_COLUMNS + (INPUT_COLUMNS if inputs else [])
        tr = read_csv(self.path("responses", f"{scenario}-{set_name}.csv"), columns)
        return doc, tr

    def _azimuth_rows(self, kind, file_name):
        """The document of a sweep or envelope run, its path and its non-empty list of azimuth rows."""
        where = self.path(kind, file_name)
        doc = read_json(where)
        rows = field(doc, "azimuths", where)
        if not isinstance(rows, list) or not rows:
            raise FigureError(f"{where}: 'azimuths' is not a non-empty list")
        return where, doc, rows

    def _sweep(self, set_name):
        where, doc, rows = self._azimuth_rows("sweep", f"d3-{set_name}.json")
        keys = ["azimuth_deg", "tilt_max_deg", "excursion_max_deg", "effort_diff", "saturation_pct",
                "recovery_time"]
        out = {k: np.array([number(field(r, k, where), f"{where}: {k}") for r in rows]) for k in keys}
        out["class"] = [str(field(r, "class", where)) for r in rows]
        out["step"] = number(field(doc, "azimuth_step_deg", where), where)
        out["doc"] = doc
        return out

    def _envelope(self, set_name):
        where, doc, rows = self._azimuth_rows("envelope", f"envelope-{set_name}.json")
        out = {
            "azimuth_deg": np.array([number(field(r, "azimuth_deg", where), where) for r in rows]),
            "critical_scale": np.array([number(field(r, "critical_scale", where), where) for r in rows]),
            "class_above": [field(r, "class_above", where) for r in rows],
            "scale_max": number(field(doc, "scale_max", where), where),
            "summary": field(doc, "summary", where),
            "coverage": field(doc, "coverage_vs_scale", where),
            "rel_tol": number(field(doc, "rel_tol", where), where),
            "doc": doc,
        }
        return out


# ---------------------------------------------------------------------------------------------------------------
# Helpers

def save(fig, out_dir, name, formats, dpi, written):
    for fmt in formats:
        path = os.path.join(out_dir, f"{name}.{fmt}")
        if fmt == "png":
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=dpi, facecolor="white")
            buf.seek(0)
            with Image.open(buf) as img:
                palette_png(img.convert("RGB")).save(path, optimize=True)
        else:
            fig.savefig(path, metadata={"CreationDate": None})
        written.append(path)
    plt.close(fig)


def hex_rgb(colour):
    colour = colour.lstrip("#")
    return tuple(int(colour[i:i + 2], 16) for i in (0, 2, 4))


def palette_png(rgb):
    """The image with a 256-colour palette and no dithering (a third of the RGB file's size): the style's own
    colours (controllers, classes, black, white) exactly, the rest adaptive (median cut) for anti-aliasing; each
    pixel takes its nearest palette colour."""
    fixed = [c for _, c in CONTROLLERS.values()] + list(CLASS_COLOURS.values()) + ["#000000", "#ffffff",
                                                                                   "#525252", "#bdbdbd"]
    fixed = list(dict.fromkeys(hex_rgb(c) for c in fixed))
    n_adaptive = 256 - len(fixed)
    adaptive = rgb.quantize(colors=n_adaptive, method=QUANTIZE_METHOD, dither=NO_DITHER)
    flat = (adaptive.getpalette() or [])[:3 * n_adaptive]
    palette = np.array(flat + [255] * (3 * n_adaptive - len(flat)), dtype=np.int64).reshape(-1, 3)
    palette = np.vstack([palette, np.array(fixed, dtype=np.int64)])
    pixels = np.asarray(rgb, dtype=np.int64)
    codes = (pixels[:, :, 0] << 16) | (pixels[:, :, 1] << 8) | pixels[:, :, 2]
    unique, inverse = np.unique(codes.ravel(), return_inverse=True)
    colours = np.stack([(unique >> 16) & 255, (unique >> 8) & 255, unique & 255], axis=1)
    nearest = np.empty(len(unique), dtype=np.uint8)
    for start in range(0, len(unique), 4096):
        block = colours[start:start + 4096]
        d = ((block[:, None, :] - palette[None, :, :]) ** 2).sum(axis=2)
        nearest[start:start + 4096] = d.argmin(axis=1)
    out = Image.fromarray(nearest[inverse].reshape(codes.shape), mode="P")
    out.putpalette([int(v) for v in palette.ravel()])
    return out


def wind_window(tr):
    """[t_on, t_off]: where the wind force is at least half its peak (the gate is 1/2 at t_on and t_off)."""
    f = np.sqrt(tr["Fw_x"] ** 2 + tr["Fw_y"] ** 2 + tr["Fw_z"] ** 2)
    if not np.any(f > 0):
        return None
    on = np.nonzero(f >= 0.5 * f.max())[0]
    return tr["t"][on[0]], tr["t"][on[-1]]


def shade_wind(ax, window, label=None):
    if window:
        ax.axvspan(window[0], window[1], label=label, **WIND_SHADE)


def closed(a):
    """Repeats the first value at the end (a polar envelope closed at 360 deg, Sec. 2.8.1)."""
    return np.append(a, a[0])


def fmt_num(v, digits=4):
    return "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{digits}g}"


# ---------------------------------------------------------------------------------------------------------------
# Figures 5, 6, 9: position and attitude responses

def responses_figure(data, scenario, sets, title, error_row=False):
    """Position (X, Y, Z) and attitude (phi, theta, psi) against time; with error_row, also X_d - X etc."""
    rows = 3 if error_row else 2
    fig, axes = plt.subplots(rows, 3, figsize=(10, 2.65 * rows + 0.4), sharex=True)
    window = None
    deg = 180 / math.pi
    panels = [("X", "Xd", "X [m]", 1.0), ("Y", "Yd", "Y [m]", 1.0), ("Z", "Zd", "Z [m]", 1.0),
              ("phi", None, r"roll $\phi$ [deg]", deg), ("theta", None, r"pitch $\theta$ [deg]", deg),
              ("psi", "psi_d", r"yaw $\psi$ [deg]", deg)]
    loaded = [(set_name,) + data.response(scenario, set_name) for set_name in sets]
    first = loaded[0][2]
    for ax, (col, ref, _, k) in zip(axes.flat, panels):
        if ref:
            ax.plot(first["t"], first[ref] * k, label="reference", **REFERENCE)
    for set_name, doc, tr in loaded:
        window = window or wind_window(tr)
        style = set_style(set_name, doc)
        for ax, (col, ref, _, k) in zip(axes.flat, panels):
            ax.plot(tr["t"], tr[col] * k, **style)
        if error_row:
            for ax, col in zip(axes[2], ("X", "Y", "Z")):
                ax.plot(tr["t"], tr[col + "d"] - tr[col], **style)
    labels = [p[2] for p in panels]
    if error_row:
        labels += [f"tracking error ${c}_d - {c}$ [m]" for c in ("X", "Y", "Z")]
    for ax, label in zip(axes.flat, labels):
        ax.set_ylabel(label)
        shade_wind(ax, window)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if window:
        handles.append(Patch(**WIND_SHADE))
        labels.append(f"wind on ({window[0]:.4g}-{window[1]:.4g} s)")
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), frameon=False, bbox_to_anchor=(0.5, -0.01))
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.05 if rows == 2 else 0.035, 1, 1))
    return fig


# ---------------------------------------------------------------------------------------------------------------
# Figure 8: the helix in 3-D, and the position error

def helix_figure(data, sets):
    fig = plt.figure(figsize=(11, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax_e = fig.add_subplot(1, 2, 2)
    window = None
    for i, set_name in enumerate(sets):
        doc, tr = data.response("d2", set_name)
        window = window or wind_window(tr)
        style = set_style(set_name, doc)
        if i == 0:
            ax.plot(tr["Xd"], tr["Yd"], tr["Zd"], label="reference", **REFERENCE)
        ax.plot(tr["X"], tr["Y"], tr["Z"], linewidth=1.0, color=style["color"], label=style["label"])
        if window:
            on = (tr["t"] >= window[0]) & (tr["t"] <= window[1])
            ax.plot(tr["X"][on], tr["Y"][on], tr["Z"][on], color=style["color"], linewidth=3.0, alpha=0.8)
            k0, k1 = np.nonzero(on)[0][[0, -1]]
            ax.scatter([tr["X"][k0], tr["X"][k1]], [tr["Y"][k0], tr["Y"][k1]], [tr["Z"][k0], tr["Z"][k1]],
                       color=style["color"], edgecolor="black", linewidth=0.4, s=18, depthshade=False)
        err = np.sqrt((tr["Xd"] - tr["X"]) ** 2 + (tr["Yd"] - tr["Y"]) ** 2 + (tr["Zd"] - tr["Z"]) ** 2)
        rmse = number(doc.get("rmse"), "rmse")
        ax_e.plot(tr["t"], err, color=style["color"], label=f"{style['label']} (RMSE {fmt_num(rmse)} m)")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_zlabel("Z [m]")
    ax.set_title("(a) trajectories (thick between the dots: wind on)")
    ax.view_init(elev=22, azim=-60)
    ax.legend(loc="upper left", fontsize=7)
    shade_wind(ax_e, window, label="wind on")
    ax_e.set_xlabel("t [s]")
    ax_e.set_ylabel(r"position error $\|r_d - r\|$ [m]")
    ax_e.set_title("(b) position error")
    ax_e.legend(loc="lower right", fontsize=7)
    fig.suptitle("D2: helical tracking under wind, PSO sets (Figure 8)")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------------------------------------------
# Figure 10: the LQR control response in D2

def control_figure(data, set_name):
    doc, tr = data.response("d2", set_name, inputs=True)
    window = wind_window(tr)
    colour = CONTROLLERS[controller_of(set_name, doc)][1]
    fig, axes = plt.subplots(3, 1, figsize=(8.5, 7.2), sharex=True)
    ax = axes[0]
    for col, c, name in (("Fw_x", "#08519c", "x"), ("Fw_y", "#6baed6", "y"), ("Fw_z", "#525252", "z")):
        ax.plot(tr["t"], tr[col], color=c, label=f"$F_{{w,{name}}}^B$")
    ax.set_ylabel("wind force [N]")
    ax.set_title("(a) body-frame wind force")
    ax.legend(loc="upper left", ncol=3)
    ax = axes[1]
    for i, c in zip(range(1, 5), ("#252525", "#3182bd", "#31a354", "#756bb1")):
        ax.plot(tr["t"], np.abs(tr[f"U{i}_n"]), color=c, linewidth=1.0,
                label=rf"$|U_{i}|/\bar U_{i}$")
    ax.set_ylabel(r"$|U_i| / \bar U_i$ [1]")
    ax.set_title(r"(b) control-input magnitudes as fractions of their bounds $\bar U$")
    ax.set_ylim(0, 1.15)
    ax.legend(loc="upper right", ncol=4)
    ax = axes[2]
    rate = tr["U1_n"] ** 2 + tr["U2_n"] ** 2 + tr["U3_n"] ** 2 + tr["U4_n"] ** 2
    cumulative = np.concatenate(([0.0], np.cumsum(0.5 * np.diff(tr["t"]) * (rate[1:] + rate[:-1]))))
    l1, = ax.plot(tr["t"], rate, color=colour, label=r"instantaneous $\Sigma_i\,(U_i/\bar U_i)^2$ (left axis)")
    ax.set_ylabel(r"$\Sigma_i\,(U_i/\bar U_i)^2$ [1]")
    ax2 = ax.twinx()
    ax2.grid(False)
    ju = number(doc.get("effort_normalized"), "effort_normalized")
    published = (doc.get("published") or {}).get("effort_normalized")
    l2, = ax2.plot(tr["t"], cumulative, color="#7f2704", linestyle="--",
                   label=f"cumulative (right axis); at $T_f$: $J_u$ = {fmt_num(ju)} s (qtune)"
                   + (f", paper {fmt_num(published)} s" if published is not None else ""))
    ax2.set_ylabel(r"cumulative [s]")
    ax.set_title("(c) normalized control effort")
    ax.set_ylim(0, max(1e-9, float(np.nanmax(rate))) * 1.6)
    ax2.set_ylim(0, max(1e-9, float(cumulative[-1])) * 1.15)
    ax.legend(handles=[l1, l2], loc="upper left", ncol=2, fontsize=7.5)
    for a in axes:
        shade_wind(a, window)
    axes[2].set_xlabel("t [s]")
    fig.suptitle(f"D2: control response of {set_label(set_name, doc)} (Figure 10)")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------------------------------------------
# Figures 11-15: the D3 sweep

def sweeps(data):
    return {s: data.sweep(s) for s in data.sets}


def published_summary(sw):
    p = sw["doc"].get("published")
    return p.get("summary", {}) if isinstance(p, dict) else {}


def azimuth_figure(sw_all, key, published_key, ylabel, title):
    fig, ax = plt.subplots(figsize=(8, 4.4))
    values = []
    for set_name, sw in sw_all.items():
        style = set_style(set_name, sw["doc"])
        worst = float(np.nanmax(sw[key]))
        style["label"] += f" (max {worst:.3g}°)"
        ax.plot(sw["azimuth_deg"], sw[key], marker="o", markersize=3, **style)
        values.extend(v for v in sw[key] if math.isfinite(v))
        paper = published_summary(sw).get(published_key)
        if paper is not None:
            ax.axhline(paper, color=style["color"], linestyle=":", linewidth=1.0)
    for level, text in ((45, "45° safe excursion"), (80, "80° near flip")):
        ax.axhline(level, **LIMIT_LINE)
        ax.text(2, level * 1.08, text, fontsize=7.5, color=LIMIT_LINE["color"])
    positive = [v for v in values if v > 0]
    if positive and max(positive) / min(positive) > 50:
        ax.set_yscale("log")
        ax.set_ylim(min(positive) / 2, 150)
    else:
        ax.set_ylim(0, 90)
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 45))
    ax.set_xlabel(r"wind azimuth $\alpha$ [deg]")
    ax.set_ylabel(ylabel)
    handles, labels = ax.get_legend_handles_labels()
    handles.append(Line2D([], [], color="#525252", linestyle=":"))
    labels.append("dotted: the paper's maximum (Table 10)")
    ax.legend(handles, labels, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title(title)
    fig.tight_layout()
    return fig


def polar_tilt_figure(sw_all):
    """(a) every controller; then H-infinity and SMC enlarged, each on its own radial scale (their worst tilts
    differ by more than an order of magnitude, so one shared enlarged panel would show SMC as a dot)."""
    enlarged = [s for s in sw_all if controller_of(s, sw_all[s]["doc"]) in ("hinf", "smc")]
    panels = [("(a) all controllers", list(sw_all))]
    for k, s in enumerate(enlarged):
        panels.append((f"({chr(ord('b') + k)}) enlarged: {set_label(s, sw_all[s]['doc'])}", [s]))
    fig = plt.figure(figsize=(3.9 * len(panels), 4.6))
    for i, (title, names) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1, projection="polar")
        for set_name in names:
            sw = sw_all[set_name]
            style = set_style(set_name, sw["doc"])
            theta = np.deg2rad(closed(sw["azimuth_deg"]))
            ax.plot(theta, closed(sw["tilt_max_deg"]), marker="o", markersize=2.5, **style)
        ax.set_title(title + "\nradius: tilt [deg]", pad=12, fontsize=8.5)
        ax.set_rlabel_position(67.5)
        ax.tick_params(axis="y", labelsize=6.5)
        ax.tick_params(axis="x", labelsize=7)
        if i == 0:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=3, fontsize=7, frameon=False)
    fig.suptitle(r"D3: directional envelopes of the maximum geometric tilt $\Theta_{g,\max}(\alpha)$ "
                 r"(Figure 13; azimuth $\alpha$: 0° = $+x_B$, 90° = $+y_B$)")
    fig.tight_layout()
    return fig


def effort_saturation_figure(sw_all):
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.2))
    for set_name, sw in sw_all.items():
        style = set_style(set_name, sw["doc"])
        base = style.pop("label")
        axes[0].plot(sw["azimuth_deg"], sw["effort_diff"], marker="o", markersize=3,
                     label=f"{base} (mean {np.nanmean(sw['effort_diff']):.4g})", **style)
        axes[1].plot(sw["azimuth_deg"], sw["saturation_pct"], marker="o", markersize=3,
                     label=f"{base} (max {np.nanmax(sw['saturation_pct']):.3g} %)", **style)
    axes[1].axhline(35, **LIMIT_LINE, label="35 % protocol limit")
    top = max(40.0, max(float(np.nanmax(sw["saturation_pct"])) for sw in sw_all.values()) * 1.1)
    axes[1].set_ylim(-1, top)
    axes[0].set_ylabel(r"$E_{diff} = \int_0^{T_f} (U_2^2 + U_3^2 + U_4^2)\,dt$ [N$^2$ s; $U_4$: N$^2$ m$^2$ s]")
    axes[1].set_ylabel(r"saturation duty $\rho_{sat}$ [%]")
    axes[0].set_title("(a) differential attitude-control effort")
    axes[1].set_title("(b) actuator-saturation duty")
    for ax in axes:
        ax.set_xlim(0, 360)
        ax.set_xticks(range(0, 361, 45))
        ax.set_xlabel(r"wind azimuth $\alpha$ [deg]")
    axes[0].legend(loc="best")
    axes[1].legend(loc="upper right")
    fig.suptitle("D3: effort and saturation against azimuth (Figure 14)")
    fig.tight_layout()
    return fig


def map_axes(ax, names, sw_all, step):
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels([set_label(s, sw_all[s]["doc"]) for s in names])
    for tick, s in zip(ax.get_yticklabels(), names):
        tick.set_color(CONTROLLERS[controller_of(s, sw_all[s]["doc"])][1])
        tick.set_fontweight("bold")
    ax.set_xlim(-step / 2, 360 - step / 2)
    ax.set_ylim(len(names) - 0.5, -0.5)
    ax.set_xticks(range(0, 360, 45))
    ax.set_xlabel(r"wind azimuth $\alpha$ [deg] (cells centred on the sampled azimuths)")
    ax.grid(False)


def maps_figure(sw_all):
    """Azimuth x controller maps: (a) the D3 class of each sampled direction, (b) its recovery time."""
    names = list(sw_all)
    step = min(sw["step"] for sw in sw_all.values())
    fig, axes = plt.subplots(2, 1, figsize=(10, 2.6 + 0.62 * len(names)))
    ax = axes[0]
    seen = set()
    for r, s in enumerate(names):
        sw = sw_all[s]
        seen.update(sw["class"])
        for a, c in zip(sw["azimuth_deg"], sw["class"]):
            ax.add_patch(plt.Rectangle((a - sw["step"] / 2, r - 0.42), sw["step"], 0.84,
                                       facecolor=CLASS_COLOURS.get(c, "#ffffff"), edgecolor="white", linewidth=0.6))
    map_axes(ax, names, sw_all, step)
    ax.set_title("(a) stability classification (Sec. 2.8.3)")
    handles = [Patch(color=CLASS_COLOURS[c], label=c.replace("_", " ") + ("" if c in seen else " (none)"))
               for c in CLASS_ORDER]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.42), ncol=4, fontsize=7.5,
              frameon=False)

    ax = axes[1]
    times = np.concatenate([sw["recovery_time"] for sw in sw_all.values()])
    positive = times[np.isfinite(times) & (times > 0)]
    vmin = float(positive.min()) if positive.size else 1e-3
    vmax = float(positive.max()) if positive.size else 1.0
    if vmax <= vmin * 1.5:
        vmin, vmax = vmin / 2, vmax * 2
    norm = LogNorm(vmin=vmin, vmax=vmax)
    cmap = plt.get_cmap("viridis")
    zero_colour, never_colour = "#f0f0f0", "#000000"
    counts = {"zero": 0, "never": 0}
    for r, s in enumerate(names):
        sw = sw_all[s]
        for a, t in zip(sw["azimuth_deg"], sw["recovery_time"]):
            if not math.isfinite(t):
                colour, counts["never"] = never_colour, counts["never"] + 1
            elif t <= 0:
                colour, counts["zero"] = zero_colour, counts["zero"] + 1
            else:
                colour = cmap(norm(t))
            ax.add_patch(plt.Rectangle((a - sw["step"] / 2, r - 0.42), sw["step"], 0.84, facecolor=colour,
                                       edgecolor="#bdbdbd" if colour == zero_colour else colour, linewidth=0.5))
    map_axes(ax, names, sw_all, step)
    ax.set_title(r"(b) post-disturbance recovery time $t_{rec}$ (Sec. 2.8.4; 8 s window)")
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=ax, pad=0.01, fraction=0.04)
    cb.set_label(r"$t_{rec}$ [s]")
    ax.legend(handles=[Patch(facecolor=zero_colour, edgecolor="#bdbdbd",
                             label=f"0 s: already within 5° and 1 rad/s when the wind ends ({counts['zero']} cells)"),
                       Patch(color=never_colour, label=f"not recovered within 8 s ({counts['never']} cells)")],
              loc="upper center", bbox_to_anchor=(0.5, -0.42), ncol=2, fontsize=7.5, frameon=False)
    # Both panels the same width although only (b) has a colour bar.
    fig.colorbar(sm, ax=axes[0], pad=0.01, fraction=0.04).ax.set_visible(False)
    fig.suptitle("D3: directional robustness maps over the 360° sweep (Figure 15)")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------------------------------------------
# Beyond the paper: the flip-robustness envelope s*(alpha)

def envelope_figure(data):
    """(a) s*(alpha) in polar form; (b) stable coverage against the scale: the step function the s* imply
    (lines) and the coverage qtune measured on its scale grid (markers), which also checks monotonicity."""
    envs = {s: data.envelope(s) for s in data.sets}
    fig = plt.figure(figsize=(11, 5.2))
    ax = fig.add_subplot(1, 2, 1, projection="polar")
    ax_c = fig.add_subplot(1, 2, 2)
    top = max(e["scale_max"] for e in envs.values())
    finite = [v for e in envs.values() for v in e["critical_scale"] if math.isfinite(v)]
    lo = min(finite) if finite else 1.0
    use_log = bool(finite) and top / lo > 20
    # Radius: log10(s*) when s* spans decades (matplotlib's polar axes take no log scale), else s*.
    radius = (lambda v: np.log10(v)) if use_log else (lambda v: v)
    for set_name, e in envs.items():
        style = set_style(set_name, e["doc"])
        s = e["critical_scale"]
        stable = ~np.isfinite(s)
        s_plot = np.where(stable, e["scale_max"], s)
        theta = np.deg2rad(closed(e["azimuth_deg"]))
        margin = number(e["summary"].get("margin"), "margin")
        az = e["summary"].get("margin_azimuth_deg")
        label = f"{style['label']}: margin {fmt_num(margin, 3)}" + (f" at {az:g}°" if az is not None else "")
        ax.plot(theta, radius(closed(s_plot)), color=style["color"], marker="o", markersize=2.5, label=label)
        if stable.any():
            ax.plot(np.deg2rad(e["azimuth_deg"][stable]), radius(s_plot[stable]), linestyle="none", marker="o",
                    markersize=6, markerfacecolor="white", markeredgecolor=style["color"])
        if az is not None and math.isfinite(margin):
            ax.plot([np.deg2rad(az)], [radius(margin)], marker="*", markersize=11, color=style["color"],
                    markeredgecolor="black", markeredgewidth=0.5)
        # Coverage implied by s*: azimuth alpha is stable at scale x < s*(alpha) (up to scale_max when null).
        grid = np.unique(np.concatenate(([1.0, e["scale_max"]], s_plot)))
        implied = [100.0 * np.mean(x < s_plot) if x < e["scale_max"] else 100.0 * np.mean(stable) for x in grid]
        ax_c.step(grid, implied, where="post", color=style["color"], label=style["label"])
        cov = e["coverage"]
        ax_c.plot([number(c["scale"], "scale") for c in cov], [number(c["coverage_pct"], "coverage") for c in cov],
                  linestyle="none", marker="o", markersize=4, markerfacecolor="white", markeredgecolor=style["color"])
    if use_log:
        r_min = math.log10(min(lo, 1.0))
        ax.set_ylim(r_min, math.log10(top) + 0.05)
        ticks = [v for v in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000) if min(lo, 1.0) <= v <= top]
        ax.set_yticks(np.log10(ticks))
        ax.set_yticklabels([f"{v:g}" for v in ticks], fontsize=6.5)
    else:
        ax.set_ylim(0, top * 1.05)
    ax.set_rlabel_position(67.5)
    ax.tick_params(axis="x", labelsize=7)
    tol = max(e["rel_tol"] for e in envs.values())
    ax.set_title(f"(a) critical scale s*(α), radius {'log ' if use_log else ''}[1]\n"
                 f"★ the margin; ○ stable up to {top:g}; bisection to {tol:g} relative", pad=10, fontsize=8.5)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=2, fontsize=7, frameon=False)
    ax_c.set_xscale("log")
    ax_c.set_xlabel("disturbance scale s (× the D3 force and moment) [1]")
    ax_c.set_ylabel("stable coverage [% of azimuths]")
    ax_c.set_ylim(-3, 103)
    ax_c.set_title("(b) coverage against scale: implied by s* (lines), measured by qtune (○)")
    ax_c.legend(loc="lower left")
    fig.suptitle("Flip-robustness envelope: the smallest multiple of the D3 disturbance that is not stable")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------------------------------------------
# Beyond the paper: convergence and run-time ECDFs of a study

def family_colour(problem):
    return CONTROLLERS[problem][1] if problem in CONTROLLERS else "#000000"


def optimizer_colours(names):
    colours, k = {}, 0
    for n in names:
        if n in OPTIMIZER_FIXED:
            colours[n] = OPTIMIZER_FIXED[n]
        else:
            free = [c for c in OPTIMIZER_COLOURS if c not in OPTIMIZER_FIXED.values()]
            colours[n] = free[k % len(free)]
            k += 1
    return colours


def grouped(rows, key_fields):
    groups = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in key_fields), []).append(r)
    return groups


def panel_grid(n, width=3.6, height=3.0):
    cols = min(n, 4) if n != 4 else 2
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows + 0.6), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def problem_title(problem):
    if problem in CONTROLLERS:
        return f"{CONTROLLERS[problem][0]} family (J)"
    return problem


def convergence_figure(rows, reproduce):
    """Rows of the study export's convergence.csv; reproduce: reproduce.json or None (reference J lines)."""
    problems = list(dict.fromkeys(r["problem"] for r in rows))
    optimizers = list(dict.fromkeys(r["optimizer"] for r in rows))
    colours = optimizer_colours(optimizers)
    groups = grouped(rows, ["problem", "optimizer"])
    fig, axes = panel_grid(len(problems))
    max_runs = 0
    families = (reproduce or {}).get("families", {}) if isinstance(reproduce, dict) else {}
    for ax, problem in zip(axes, problems):
        all_pos = True
        for opt in optimizers:
            g = groups.get((problem, opt))
            if not g:
                continue
            x = np.array([r["evaluations"] for r in g])
            med = np.array([r["median"] for r in g])
            q1 = np.array([r["q1"] for r in g])
            q3 = np.array([r["q3"] for r in g])
            runs = int(max(r["runs"] for r in g))
            max_runs = max(max_runs, runs)
            all_pos &= bool(np.all(q1[np.isfinite(q1)] > 0))
            label = f"{opt} ({runs} run{'s' if runs != 1 else ''})"
            ax.plot(x, med, color=colours[opt], label=label, drawstyle="steps-post")
            if runs > 1:
                ax.fill_between(x, q1, q3, color=colours[opt], alpha=0.2, linewidth=0, step="post")
        fam = families.get(problem, {}) if isinstance(families, dict) else {}
        for key, text, ls in (("published_pso_j", "published PSO set", "--"), ("baseline_j", "baseline set", ":")):
            v = fam.get(key) if isinstance(fam, dict) else None
            if isinstance(v, (int, float)) and math.isfinite(v):
                ax.axhline(v, color="#525252", linestyle=ls, linewidth=1.0, label=f"J of the {text}: {v:.4g}")
        ax.set_xscale("log")
        if all_pos:
            ax.set_yscale("log")
        ax.set_xlabel("evaluations")
        # The cost's unit as the study stored it (d2-rmse: m); J and the test functions are dimensionless.
        unit = next((r.get("cost_unit") for r in rows if r["problem"] == problem and r.get("cost_unit")), "")
        ax.set_ylabel("best cost so far" + (" J" if problem in CONTROLLERS else "") + f" [{unit or 1}]")
        ax.set_title(problem_title(problem), color=family_colour(problem))
        ax.legend(loc="upper right", fontsize=7)
    what = "median and IQR band over seeds" if max_runs > 1 else "one run per optimizer"
    fig.suptitle(f"Optimizer convergence: best cost against evaluations ({what})")
    fig.tight_layout()
    return fig


def ecdf_figure(rows):
    """Rows of the study export's ecdf.csv."""
    problems = list(dict.fromkeys(r["problem"] for r in rows))
    optimizers = list(dict.fromkeys(r["optimizer"] for r in rows))
    colours = optimizer_colours(optimizers)
    groups = grouped(rows, ["problem", "optimizer"])
    fig, axes = panel_grid(len(problems))
    for ax, problem in zip(axes, problems):
        for opt in optimizers:
            g = groups.get((problem, opt))
            if not g:
                continue
            runs, targets = int(g[0]["runs"]), int(g[0]["targets"])
            ax.step([r["evaluations"] for r in g], [r["fraction"] for r in g], where="post", color=colours[opt],
                    label=f"{opt} ({runs} run{'s' if runs != 1 else ''} x {targets} targets)")
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("fraction of (run, target) pairs reached")
        ax.set_title(problem_title(problem), color=family_colour(problem))
        ax.legend(loc="upper left", fontsize=7)
    fig.suptitle("Run-time ECDFs: the fraction of targets reached within a number of evaluations")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------------------------------------------

def main(argv):
    ap = argparse.ArgumentParser(prog="figures.py", description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="the data directory scripts/figures.sh writes")
    ap.add_argument("--out", required=True, help="where the figures go")
    ap.add_argument("--no-pdf", action="store_true", help="PNG only")
    ap.add_argument("--dpi", type=int, default=120, help="PNG resolution (default 120)")
    args = ap.parse_args(argv)
    if not 30 <= args.dpi <= 600:
        raise FigureError(f"--dpi {args.dpi}: must be in [30, 600]")
    data = Data(args.data)
    data.preload()
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        raise FigureError(f"cannot create {args.out}: {e}")
    if not os.access(args.out, os.W_OK):
        raise FigureError(f"{args.out}: not writable")
    formats = ["png"] if args.no_pdf else ["png", "pdf"]
    written = []
    study = data.path("study-csv")
    reproduce_path = data.path("reproduce.json")
    reproduce = read_json(reproduce_path) if os.path.isfile(reproduce_path) else None
    convergence_rows = ecdf_rows = None
    if os.path.isfile(os.path.join(study, "convergence.csv")):
        convergence_rows = read_text_csv(os.path.join(study, "convergence.csv"),
                                         ["evaluations", "runs", "median", "q1", "q3"], ["problem", "optimizer"],
                                         ["cost_unit"])
    else:
        print(f"{PROG}: no {study}/convergence.csv: no convergence figure", file=sys.stderr)
    if os.path.isfile(os.path.join(study, "ecdf.csv")):
        ecdf_rows = read_text_csv(os.path.join(study, "ecdf.csv"), ["evaluations", "targets", "runs", "fraction"],
                                  ["problem", "optimizer"])
    else:
        print(f"{PROG}: no {study}/ecdf.csv: no ECDF figure", file=sys.stderr)

    def out(fig, name):
        save(fig, args.out, name, formats, args.dpi, written)

    with_baseline = ["pid-baseline"] + data.sets
    out(responses_figure(data, "s1", with_baseline, "S1: nominal step responses, the baseline PID and the PSO sets "
                         "(Figure 5)"), "fig05-s1-responses")
    out(responses_figure(data, "d1", with_baseline, "D1: step responses under a 1.90 N body-frame wind force, "
                         "the baseline PID and the PSO sets (Figure 6)"), "fig06-d1-responses")
    out(helix_figure(data, data.sets), "fig08-d2-helix-3d")
    out(responses_figure(data, "d2", data.sets, "D2: position and attitude during helical tracking under a "
                         "3.74 N wind force, PSO sets (Figure 9; last row: the tracking errors)", error_row=True),
        "fig09-d2-responses")
    out(control_figure(data, "lqr-pso"), "fig10-d2-lqr-control")
    sw = sweeps(data)
    out(azimuth_figure(sw, "tilt_max_deg", "worst_tilt_deg", r"maximum geometric tilt $\Theta_{g,\max}$ [deg]",
                       "D3: maximum geometric tilt against wind azimuth (Figure 11)"), "fig11-d3-tilt")
    out(azimuth_figure(sw, "excursion_max_deg", "worst_excursion_deg",
                       r"maximum roll-pitch excursion $\Theta_{exc,\max}$ [deg]",
                       "D3: maximum individual-axis roll-pitch excursion against wind azimuth (Figure 12)"),
        "fig12-d3-excursion")
    out(polar_tilt_figure(sw), "fig13-d3-tilt-polar")
    out(effort_saturation_figure(sw), "fig14-d3-effort-saturation")
    out(maps_figure(sw), "fig15-d3-maps")
    out(envelope_figure(data), "envelope-polar")
    if convergence_rows is not None:
        out(convergence_figure(convergence_rows, reproduce), "convergence")
    if ecdf_rows is not None:
        out(ecdf_figure(ecdf_rows), "study-ecdf")
    for p in written:
        print(p)
    print(f"{PROG}: {len(written)} files in {args.out}", file=sys.stderr)


if __name__ == "__main__":
    try:
        main(sys.argv[1:])
    except FigureError as e:
        fail(e)
    except OSError as e:
        fail(f"cannot write a figure: {e}")
    except (KeyError, TypeError, ValueError, IndexError) as e:
        fail(f"unexpected content in the data ({type(e).__name__}: {e}); rerun scripts/figures.sh")

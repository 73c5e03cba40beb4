"""Reading curves back out of a PNG plot, independently of the code that drew it.

A curve's pixels are those whose colour is the series colour over white (anti-aliased
pixels included, with at least half of its strength; two curves drawn over each other
are read as one). The map from data to pixels is not taken from the plotting code: it is
recovered from the pixels themselves (the leftmost and rightmost pixels are the first and
last sample, the top and bottom ones the largest and smallest value) and must then hold
for every sample: each sample has a pixel of the curve within `TOL` pixels of where the
map puts it, and every pixel of the curve lies within `TOL` pixels of the polyline
through the mapped samples. The Rust tests do the same with fmi2_testkit::plot.
"""
import numpy as np
from PIL import Image
from scipy import ndimage

TOL = 2.5
LEGEND_BORDER = (180, 180, 180)


def read_rgb(path):
    """The PNG as an (h, w, 3) array of floats."""
    return np.asarray(Image.open(path).convert("RGB"), dtype=float)


def _on_segment(img, p, q):
    """Per pixel, t in [0, 1] with the pixel = p + t (q - p) (NaN where it is not)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    d = q - p
    t = ((img - p) @ d) / (d @ d)
    resid = np.abs(img - (p + t[..., None] * d)).max(axis=-1)
    return np.where((resid < 6.0) & (t > -0.05) & (t < 1.05), t, np.nan)


def is_curve(img, colors):
    """Per pixel, whether it shows one of `colors` over white with at least half its
    strength, or (two colours drawn over each other) a blend of the two."""
    white = (255.0, 255.0, 255.0)
    hit = np.zeros(img.shape[:2], dtype=bool)
    for c in colors:
        hit |= _on_segment(img, white, c) >= 0.5
    if len(colors) == 2:
        hit |= ~np.isnan(_on_segment(img, colors[0], colors[1]))
    return hit


def legend_mask(img):
    """True inside the bounding boxes of the legends (their border colour's clusters)."""
    border = np.all(img == np.asarray(LEGEND_BORDER, dtype=float), axis=-1)
    mask = np.zeros(border.shape, dtype=bool)
    labels, _ = ndimage.label(border, structure=np.ones((3, 3)))
    for sl in ndimage.find_objects(labels):
        ys, xs = sl
        if ys.stop - ys.start > 8 and xs.stop - xs.start > 20:   # a box, not a stray pixel
            mask[ys.start - 1:ys.stop + 1, xs.start - 1:xs.stop + 1] = True
    return mask


def curve_pixels(img, colors, cols, mask=None):
    """(x, y) of the pixels of `colors` (see `is_curve`) in the column range `cols`,
    outside `mask`, within the box the first colour alone reaches (its plot area: blends
    of two colours also match some grey of the text around it)."""
    band = np.zeros(img.shape[:2], dtype=bool)
    band[:, cols[0]:cols[1]] = True
    if mask is not None:
        band &= ~mask
    ys, xs = np.nonzero(is_curve(img, colors[:1]) & band)
    assert len(ys), f"no pixel of {colors[0]}"
    band[:ys.min() - 3] = False
    band[ys.max() + 4:] = False
    band[:, :xs.min() - 3] = False
    band[:, xs.max() + 4:] = False
    ys, xs = np.nonzero(is_curve(img, colors) & band)
    return np.column_stack([xs, ys]).astype(float)


class AffineMap:
    """The data-to-pixel map of one panel, recovered from a curve's pixel extent."""

    def __init__(self, pixels, t, v):
        self.x0, self.x1 = pixels[:, 0].min(), pixels[:, 0].max()
        self.ytop, self.ybot = pixels[:, 1].min(), pixels[:, 1].max()
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self.vmin, self.vmax = float(np.min(v)), float(np.max(v))
        assert self.x1 - self.x0 > 100 and self.ybot - self.ytop > 20, "curve too small to read"

    def __call__(self, t, v):
        x = self.x0 + (np.asarray(t) - self.t0) / (self.t1 - self.t0) * (self.x1 - self.x0)
        y = self.ybot - (np.asarray(v) - self.vmin) / (self.vmax - self.vmin) * (self.ybot - self.ytop)
        return np.column_stack([x, y])


def distance_to_polyline(points, line):
    """Distance of each point to the polyline through `line` (rows sorted by x); only
    segments within 2 TOL in x are considered (farther is far anyway)."""
    a, b = line[:-1], line[1:]
    out = np.empty(len(points))
    for i, p in enumerate(points):
        # only the segments whose x span is near the point
        near = (np.minimum(a[:, 0], b[:, 0]) <= p[0] + 2 * TOL) & (np.maximum(a[:, 0], b[:, 0]) >= p[0] - 2 * TOL)
        aa, bb = a[near], b[near]
        d = bb - aa
        L = np.maximum((d ** 2).sum(axis=1), 1e-12)
        u = np.clip(((p - aa) * d).sum(axis=1) / L, 0.0, 1.0)
        out[i] = np.sqrt((((aa + u[:, None] * d) - p) ** 2).sum(axis=1)).min() if len(aa) else np.inf
    return out


def check_curves(pixels, curves, legend=None):
    """`curves`: (name, mapped samples, minimum coverage, line width) of the curves drawn
    with these pixels. Every pixel must lie within TOL (plus half the extra width) of one
    of the polylines; of each curve's samples (outside the `legend` mask) at least the
    minimum coverage must have a pixel within TOL. Returns the worst pixel distance (in
    units of each curve's tolerance) and the coverage of each curve."""
    assert len(pixels) > 50, f"only {len(pixels)} pixels"
    tol = lambda width: TOL + (width - 1) / 2.0
    far = np.min([distance_to_polyline(pixels, m) / tol(wd) for _, m, _, wd in curves], axis=0)
    worst = float(far.max())
    assert worst <= 1.0, f"a pixel {worst:.2f} tolerances from every curve, at {pixels[np.argmax(far)]}"
    coverage = {}
    for name, mapped, least, _ in curves:
        use = mapped
        if legend is not None:
            h, w = legend.shape
            ij = np.clip(np.round(mapped).astype(int), 0, [w - 1, h - 1])
            use = mapped[~legend[ij[:, 1], ij[:, 0]]]
        hit = np.array([np.min(np.abs(pixels - m).max(axis=1)) <= TOL for m in use])
        coverage[name] = float(hit.mean())
        assert coverage[name] >= least, f"{name}: only {coverage[name]:.1%} of the samples are drawn"
    return worst, coverage


# The run plot's colours (cosim's chart palette, matplotlib's tab10, as cosim/src/plot.rs
# assigns them): output blue, reference orange (dashed, 2 px), error red, control green.
BLUE, ORANGE, GREEN, RED = (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40)


def check_run_plot(path, data, joints, t_from):
    """The run plot of a tracking system (one column per joint: output and reference,
    error, control) against the recorded `data` from `t_from` on; `joints` lists the
    (output, reference, control) column names of each joint. Returns, per joint and
    curve, the worst pixel distance in tolerances."""
    img = read_rgb(path)
    width = img.shape[1]
    legend = legend_mask(img)
    win = data["time"] >= t_from - 1e-9
    t = data["time"][win]
    worst = {}
    for j, (out, ref, ctrl) in enumerate(joints):
        cols = (j * width // len(joints), (j + 1) * width // len(joints))
        y, r, u = data[out][win], data[ref][win], data[ctrl][win]
        px = curve_pixels(img, [BLUE, ORANGE], cols, mask=legend)
        m = AffineMap(px, t, np.concatenate([y, r]))
        worst[(j, "y, r")] = check_curves(px, [("y", m(t, y), 0.99, 1), ("r", m(t, r), 0.5, 2)], legend)[0]
        for name, color, v in [("e", RED, y - r), ("u", GREEN, u)]:
            px = curve_pixels(img, [color], cols, mask=legend)
            m = AffineMap(px, t, v)
            worst[(j, name)] = check_curves(px, [(name, m(t, v), 0.99, 1)], legend)[0]
    return worst

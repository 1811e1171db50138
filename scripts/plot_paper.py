#!/usr/bin/env python3
"""Draw the paper's Figs. 1-4 and 6 (Smith, Self & Cheeseman, section 5) from the
paper_figures.json that `smap paper-figures --out DIR` writes.

Every position is drawn with its 99.9% confidence ellipse, as the paper draws them:
{p : (p - p_hat)^T C_xy^-1 (p - p_hat) <= chi2_2(0.999) = 13.8155}, C_xy the position
block of the entry's covariance. Writes fig1 ... fig4, fig6 as PNG and SVG.

    plot_paper.py DIR [-o OUTDIR]
"""
import argparse
import json
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:  # one clear line on stderr
    sys.stderr.write("plot_paper.py: needs matplotlib and numpy (%s); "
                     "install python3-matplotlib python3-numpy\n" % e)
    sys.exit(2)

COLORS = {"robot": "#1f4e9c", "object1": "#c0392b", "object2": "#1e8449",
          "world": "#555555", "measured": "#d68910", "gate": "#8e44ad"}


def ellipse_points(mean, cov, chi2):
    """The boundary of (p - mean)^T C^-1 (p - mean) = chi2 for the 2x2 position block."""
    c = np.asarray(cov, dtype=float)[:2, :2]
    w, v = np.linalg.eigh(0.5 * (c + c.T))
    t = np.linspace(0.0, 2.0 * np.pi, 120)
    circle = np.vstack([np.cos(t), np.sin(t)])
    return np.asarray(mean, dtype=float)[:2, None] + v @ (np.sqrt(chi2 * np.clip(w, 0, None))[:, None] * circle)


def draw_ellipse(ax, g, chi2, color, label=None, style="-", width=1.6):
    pts = ellipse_points(g["mean"], g["covariance"], chi2)
    ax.plot(pts[0], pts[1], style, color=color, lw=width, label=label)


def draw_pose(ax, mean, color, size=0.25, label=None, marker_only=False):
    """A pose as a dot with a heading tick (a frame's x axis)."""
    x, y = mean[0], mean[1]
    ax.plot([x], [y], "o", color=color, ms=4, label=label)
    if not marker_only and len(mean) > 2:
        ax.annotate("", xy=(x + size * np.cos(mean[2]), y + size * np.sin(mean[2])), xytext=(x, y),
                    arrowprops=dict(arrowstyle="-|>", color=color, lw=1.2))


def draw_entry(ax, g, chi2, color, label, style="-", text=None):
    draw_ellipse(ax, g, chi2, color, label=label, style=style)
    draw_pose(ax, g["mean"], color)
    if text:
        ax.text(g["mean"][0] + 0.08, g["mean"][1] + 0.08, text, color=color, fontsize=9)


def finish(ax, title):
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=7, loc="best", framealpha=0.85)


def save(fig, out_dir, name):
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out_dir, "%s.%s" % (name, ext)), dpi=90)
    plt.close(fig)


def gate_region(predicted_mean, S, threshold):
    """The projection onto (x, y) of the 3-dof gate nu^T S^-1 nu <= threshold around the
    prediction: the ellipse of the position block of S at the same threshold."""
    return {"mean": predicted_mean, "covariance": S}, threshold


def fig1(ex, chi2, out_dir):
    f = ex["fig1"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.6))
    w = f["world_frame"]
    draw_pose(a, w["robot_start"]["mean"], COLORS["robot"], label="robot at the world origin (exact)")
    draw_entry(a, w["object1"], chi2, COLORS["object1"], "object #1 sensed, C(z1)", text="#1")
    draw_entry(a, w["motion_end"], chi2, COLORS["robot"], "planned motion end-point, C(y_R)",
               style="--", text="R'")
    finish(a, "World reference (P(collision) = %.1g)" % f["collision_probability"])
    r = f["robot_frame"]
    draw_pose(b, r["robot"]["mean"], COLORS["robot"], label="robot (its own frame)")
    draw_entry(b, r["world"], chi2, COLORS["world"], "world origin, x_RW = ⊖x_R", text="W")
    draw_entry(b, r["object1"], chi2, COLORS["object1"], "object #1, x_R1 = ⊖x_R ⊕ x_1", text="#1")
    g = f["object1_growth"]
    finish(b, "Robot reference: det C(#1) %.2g -> %.2g" % (g["det_world"], g["det_robot_frame"]))
    fig.suptitle("Fig. 1  The robot senses object #1 and moves", fontsize=11)
    save(fig, out_dir, "fig1")


def sensing_figure(ex, chi2, out_dir, key, name, z_key, title, world_extra):
    f = ex[key]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.6))
    w = f["world_frame"]
    draw_pose(a, [0, 0, 0], COLORS["world"], label="world origin")
    draw_entry(a, w["robot"], chi2, COLORS["robot"], "robot x_R", text="R")
    draw_entry(a, w["object1"], chi2, COLORS["object1"], "object #1 x_1", text="#1")
    world_extra(a, w)
    finish(a, "World reference")
    r = f["robot_frame"]
    gate = f["gate"]
    draw_pose(b, [0, 0, 0], COLORS["robot"], label="robot")
    draw_entry(b, r["object1_predicted"], chi2, COLORS["object1"], "object #1 predicted, ⊖x_R ⊕ x_1",
               text="#1")
    region, level = gate_region(r["object1_predicted"]["mean"], r["S"], gate["threshold"])
    draw_ellipse(b, region, level, COLORS["gate"], label="gate chi2_3(%.3g) = %.2f (projection)"
                 % (gate["probability"], gate["threshold"]), style=":")
    draw_entry(b, r[z_key], chi2, COLORS["measured"], "measurement %s, C(%s)" % (z_key, z_key),
               text=z_key)
    verdict = "passes" if gate["passed"] else "fails"
    finish(b, "Robot reference: NIS %.3g %s the gate (d = %.2f)" % (gate["nis"], verdict,
                                                                     gate["mahalanobis"]))
    fig.suptitle(title, fontsize=11)
    save(fig, out_dir, name)


def fig2(ex, chi2, out_dir):
    def extra(a, w):
        draw_entry(a, w["object2"], chi2, COLORS["object2"], "object #2, x_R ⊕ z2 (new)", text="#2")
    sensing_figure(ex, chi2, out_dir, "fig2", "fig2", "z2",
                   "Fig. 2  The robot senses object #2: it cannot be object #1", extra)


def fig3(ex, chi2, out_dir):
    def extra(a, w):
        draw_entry(a, w["object2"], chi2, COLORS["object2"], "object #2 x_2", text="#2")
        draw_entry(a, w["object1_sighted"], chi2, COLORS["measured"], "object #1 as sighted, x_R ⊕ z3",
                   style="--")
    sensing_figure(ex, chi2, out_dir, "fig3", "fig3", "z3",
                   "Fig. 3  The robot senses object #1 again", extra)


def fig4(ex, chi2, out_dir):
    f = ex["fig4"]
    truth = ex["inputs"]["truth"]
    fig, ax = plt.subplots(figsize=(7.5, 5.6))
    draw_pose(ax, [0, 0, 0], COLORS["world"], label="world origin")
    rows = []
    for name, label in (("robot", "robot"), ("object1", "object #1"), ("object2", "object #2")):
        c = COLORS[name]
        draw_ellipse(ax, f["before"][name], chi2, c, label="%s before" % label, style="--", width=1.0)
        draw_entry(ax, f["after"][name], chi2, c, "%s after" % label)
        ax.plot([truth[name][0]], [truth[name][1]], "x", color=c, ms=7)
        rows.append("%s: det %.2g -> %.2g, trace %.3g -> %.3g" % (
            label, f["before"][name]["det"], f["after"][name]["det"],
            f["before"][name]["trace"], f["after"][name]["trace"]))
    ax.plot([], [], "x", color="k", label="truth")
    ax.text(0.02, 0.02, "\n".join(rows), transform=ax.transAxes, fontsize=7.5, va="bottom",
            bbox=dict(fc="white", ec="0.7", alpha=0.9))
    finish(ax, "Fig. 4  The updated estimates after the constraint (Case II, NIS %.3g)"
           % f["update"]["nis"])
    save(fig, out_dir, "fig4")


def rectangle_outline(ax, points, color, style, label):
    xy = np.array([p["mean"][:2] if isinstance(p, dict) else p[:2] for p in points])
    xy = np.vstack([xy, xy[:1]])
    ax.plot(xy[:, 0], xy[:, 1], style, color=color, lw=0.9, label=label)


def fig6(doc, chi2, out_dir):
    f = doc["fig6"]
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.8))
    panels = (("before", None, "Before: |h(x)| = %.3g" % f["before"]["h_norm"]),
              ("before", "exact_iekf", "After, exact C(v) = 0 (IEKF, %d it.): |h| = %.1e"
               % (f["exact_iekf"]["iterations"], f["exact_iekf"]["h_norm"])),
              ("before", "loose", "After, loose C(v) = %.3g² I: |h| = %.3g"
               % (f["loose_sigma"], f["loose"]["h_norm"])))
    names = ["i", "j", "k", "l"]
    for ax, (base, after, title) in zip(axes, panels):
        for p in f["poses"]:
            draw_pose(ax, p["mean"], COLORS["robot"])
        ax.plot([], [], "o", color=COLORS["robot"], ms=4, label="robot poses")
        rectangle_outline(ax, f["truth"], "0.4", ":", "true rectangle")
        style = "--" if after else "-"
        width = 1.0 if after else 1.6
        for n, p in zip(names, f[base]["points"]):
            draw_ellipse(ax, p, chi2, COLORS["object1"], style=style, width=width)
            ax.plot([p["mean"][0]], [p["mean"][1]], "o", color=COLORS["object1"], ms=3)
            ax.text(p["mean"][0] + 0.1, p["mean"][1] + 0.1, n, color=COLORS["object1"], fontsize=9)
        ax.plot([], [], style, color=COLORS["object1"], label="before")
        if not after:
            rectangle_outline(ax, f[base]["points"], COLORS["object1"], "-", None)
        if after:
            for p in f[after]["points"]:
                draw_ellipse(ax, p, chi2, COLORS["object2"])
                ax.plot([p["mean"][0]], [p["mean"][1]], "o", color=COLORS["object2"], ms=3)
            rectangle_outline(ax, f[after]["points"], COLORS["object2"], "-", "after")
        finish(ax, title)
    fig.suptitle("Fig. 6  Application of a rectangular shape constraint", fontsize=11)
    save(fig, out_dir, "fig6")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dir", metavar="DIR", help="directory with paper_figures.json")
    parser.add_argument("-o", "--out", help="where to write the figures (default: DIR)")
    args = parser.parse_args()
    path = os.path.join(args.dir, "paper_figures.json")
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        sys.stderr.write("plot_paper.py: cannot read %s: %s\n" % (path, e))
        return 2
    out_dir = args.out or args.dir
    os.makedirs(out_dir, exist_ok=True)
    chi2 = doc["ellipse_chi2"]
    ex = doc["example"]
    fig1(ex, chi2, out_dir)
    fig2(ex, chi2, out_dir)
    fig3(ex, chi2, out_dir)
    fig4(ex, chi2, out_dir)
    fig6(doc, chi2, out_dir)
    return 0


if __name__ == "__main__":
    sys.exit(main())

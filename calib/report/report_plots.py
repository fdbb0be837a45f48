"""Plots of a calibration report, drawn with matplotlib (Debian python3-matplotlib).

Embedded in the calib binary at build time and run as
    python3 report_plots.py PLOT_DATA.json OUT_DIR
PLOT_DATA.json holds any of:
  "errors": [{"label": "before", "values": [mm...]}, ...] -> errors.png
  "singular_values": [...], "tolerance": t, "rank": r  -> singular_values.png
  "correlation": {"names": [...], "matrix": [[...]]}   -> correlation.png
Exit 3 when matplotlib is missing (the report is then written without plots).
"""
import json
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(3)


def errors_plot(series, path):
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
    top = max(max(s["values"]) for s in series) or 1.0
    bins = [top * i / 40 for i in range(41)]
    colors = ["#c0504d", "#4f81bd", "#9bbb59"]
    for i, s in enumerate(series):
        ax.hist(s["values"], bins=bins, alpha=0.6, label=s["label"], color=colors[i % 3])
    ax.set_xlabel("per-sample Euclidean error [mm]")
    ax.set_ylabel("samples")
    ax.set_title("End-effector error per sample")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def spectrum_plot(values, tolerance, rank, path):
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
    floor = tolerance * 1e-3 if tolerance > 0 else 1e-16
    shown = [max(v, floor) for v in values]
    colors = ["#4f81bd" if i < rank else "#c0504d" for i in range(len(values))]
    ax.bar(range(1, len(values) + 1), shown, color=colors)
    ax.set_yscale("log")
    if tolerance > 0:
        ax.axhline(tolerance, color="k", linestyle="--", linewidth=1, label="rank tolerance")
        ax.legend()
    ax.set_xlabel("index i")
    ax.set_ylabel("singular value (scaled Jacobian)")
    ax.set_title("Singular value spectrum: rank %d of %d" % (rank, len(values)))
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def correlation_plot(names, matrix, path):
    n = len(names)
    size = min(12.0, max(5.0, 0.16 * n + 2.5))
    fig, ax = plt.subplots(figsize=(size + 1.2, size), dpi=100)
    im = ax.imshow(matrix, cmap="RdBu_r", vmin=-1, vmax=1)
    ax.set_xticks(range(n))
    ax.set_yticks(range(n))
    fs = max(4, min(9, int(300 / max(n, 1))))
    ax.set_xticklabels(names, rotation=90, fontsize=fs)
    ax.set_yticklabels(names, fontsize=fs)
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="correlation")
    ax.set_title("Correlation of the identifiable parameters")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main():
    data = json.load(open(sys.argv[1]))
    out = sys.argv[2]
    if data.get("errors"):
        errors_plot(data["errors"], os.path.join(out, "errors.png"))
    if data.get("singular_values"):
        spectrum_plot(data["singular_values"], data.get("tolerance", 0.0), data.get("rank", 0),
                      os.path.join(out, "singular_values.png"))
    corr = data.get("correlation")
    if corr and corr.get("names"):
        correlation_plot(corr["names"], corr["matrix"], os.path.join(out, "correlation.png"))


if __name__ == "__main__":
    main()

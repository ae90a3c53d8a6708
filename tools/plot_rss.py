#!/usr/bin/env python3
"""Plots a soak run's resident memory over time: tools/plot_rss.py RSS_CSV OUTPUT_PNG --title TITLE [--mark LABEL].

RSS_CSV is what tools/soak_slam.sh or tools/soak_train.sh write: `seconds,<progress>,rss_mib`, the progress column
(frames tracked or steps done) drawn on a second axis. --mark draws a line where the progress stops growing (the
end of tracking: global BA and filler follow) with LABEL next to it. Needs matplotlib (the venv has it, through evo).
"""

import argparse
import csv
import os
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rss_csv")
    parser.add_argument("output_png")
    parser.add_argument("--title", required=True)
    parser.add_argument("--mark", help="label of a line where the progress column reaches its final value")
    args = parser.parse_args()

    with open(args.rss_csv, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [[float(v) for v in row] for row in reader if row]
    if not rows:
        raise SystemExit(f"{args.rss_csv}: no samples")
    seconds, progress, rss = zip(*rows)

    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(seconds, rss, color="tab:blue")
    ax.set_xlabel("seconds")
    ax.set_ylabel("RSS [MiB]")
    ax.set_ylim(bottom=0)
    twin = ax.twinx()
    twin.plot(seconds, progress, color="tab:orange", linewidth=1)
    twin.set_ylabel(f"{header[1]} (orange)")
    if args.mark:
        done = next(t for t, p in zip(seconds, progress) if p >= progress[-1])
        ax.axvline(done, color="grey", linestyle="--", linewidth=1)
        ax.text(done, 0.2 * max(rss), " " + args.mark, fontsize=8)
    ax.set_title(args.title, fontsize=9)
    fig.tight_layout()
    # Atomic, as every output of the project: a killed run leaves the previous plot.
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(args.output_png)), suffix=".png")
    os.close(fd)
    fig.savefig(tmp, dpi=100)
    os.chmod(tmp, 0o644)  # mkstemp's 0600 is not what a plot in docs/ should have
    os.replace(tmp, args.output_png)


if __name__ == "__main__":
    main()

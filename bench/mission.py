"""The mission against its targets and its peers, on the same worlds and seeds.

    python -m bench.mission [--worlds default,floorplan:...] [--max-sim-time 7200]
                            [--strategies utility,nearest,explore_lite] [--out DIR]

For every world and strategy it runs `semantic-explorer run`'s mission and prints a Markdown
table (coverage, semantic accuracy, collisions, termination, wall time, path length, T90,
T95, path to 90 % and 95 %), the default strategy's path to 95 % over the better peer's, the
three largest semantic confusions of each run (report.json's `semantic_errors`), and writes
the table to OUT/table.md and a plot of coverage against path length per world
(OUT/coverage_vs_path.png).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

PLANS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "floorplans"
WORLDS = (
    "default",
    *(f"floorplan:{PLANS / n}.png" for n in ("office_a", "lab_a_scan", "Freiburg79_scan")),
)


def _m(value: float | None) -> str:
    """A path length [m] to one decimal, or "—" when never reached."""
    return "—" if value is None else f"{value:.1f}"


def _short(world: str) -> str:
    return Path(world.split(":", 1)[1]).stem if world.startswith("floorplan:") else world


def main(argv: list[str] | None = None) -> None:
    from mission.app import SimMission, run_sim_mission
    from trees.exploration import TreeParams

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--worlds", default=",".join(WORLDS))
    ap.add_argument("--strategies", default="utility,nearest,explore_lite")
    ap.add_argument("--max-sim-time", type=float, default=7200.0)
    ap.add_argument("--out", default="out/bench_mission")
    args = ap.parse_args(argv)
    out = Path(args.out)
    rows, runs = [], {}
    for world in args.worlds.split(","):
        for strategy in args.strategies.split(","):
            params = TreeParams()
            params = replace(params, exploration=replace(params.exploration, strategy=strategy))
            mission = SimMission(world=world, params=params, max_sim_time_s=args.max_sim_time)
            report = run_sim_mission(mission, out / _short(world) / strategy, progress=None)
            runs[(world, strategy)] = report
            t90, t95 = report["t90_s"], report["t95_s"]
            rows.append(
                f"| {_short(world)} | {strategy} | {report['coverage']:.3f} | "
                f"{report['semantic_accuracy']:.3f} | {report['collisions']} | "
                f"{report['termination_reason']} | {report['wall_time_s']:.0f} | "
                f"{report['path_length_m']:.1f} | {t90 if t90 is None else round(t90)} | "
                f"{t95 if t95 is None else round(t95)} | {_m(report['path_to_90_m'])} | "
                f"{_m(report['path_to_95_m'])} |"
            )
    header = (
        "| world | strategy | coverage | semantic acc. | collisions | termination | wall s "
        "| path m | T90 s | T95 s | path to 90 % m | path to 95 % m |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    table = header + "\n" + "\n".join(rows)
    print(table)
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(table + "\n")
    print(
        "\ntargets: coverage ≥ 0.95, semantic accuracy ≥ 0.90, no collisions, no_frontiers, "
        "≤ 180 s wall per world; utility path ≤ 0.9 × the better peer's"
    )
    for world in args.worlds.split(","):
        ran = [runs[(world, s)] for s in ("nearest", "explore_lite") if (world, s) in runs]
        if (world, "utility") not in runs or not ran:
            print(f"{_short(world)}: utility and a peer were not both run: no path ratio")
            continue
        ours = runs[(world, "utility")]["path_to_95_m"]
        peers = [r["path_to_95_m"] for r in ran if r["path_to_95_m"] is not None]
        if ours is not None and peers:
            print(
                f"{_short(world)}: utility path to 95 % / better peer's = {ours / min(peers):.2f}"
            )
        else:
            print(f"{_short(world)}: not every strategy reached 95 %: no path ratio")
    for (world, strategy), report in runs.items():
        errors = ", ".join(
            f"{e['truth']} painted {e['painted']} {100 * e['fraction']:.1f} %"
            for e in report["semantic_errors"][:3]
        )
        print(f"{_short(world)} {strategy}: largest semantic confusions: {errors or 'none'}")
    _plot(runs, out / "coverage_vs_path.png")


def _plot(runs: dict[tuple[str, str], dict], path: Path) -> None:  # type: ignore[type-arg]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    worlds = sorted({w for w, _ in runs})
    fig, axes = plt.subplots(1, len(worlds), figsize=(5 * len(worlds), 4), squeeze=False)
    for ax, world in zip(axes[0], worlds, strict=True):
        for (w, strategy), report in runs.items():
            if w != world:
                continue
            trace = report["coverage_trace"]
            ax.plot(trace["path_m"], trace["coverage"], label=strategy)
        ax.set_title(_short(world))
        ax.set_xlabel("path length [m]")
        ax.set_ylabel("coverage")
        ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    main()

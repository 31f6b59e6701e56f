"""The mission against its targets and its peers, on the same worlds and seeds.

    python -m bench.mission [--worlds default,floorplan:...] [--max-sim-time 7200]
                            [--strategies utility,nearest,explore_lite] [--seeds 0,1,...]
                            [--jobs N] [--out DIR]

For every world, seed and strategy it runs `semantic-explorer run`'s mission and prints a
Markdown table (coverage, semantic accuracy, collisions, termination, wall time, path length,
T90, T95, path to 90 % and 95 %), the default strategy's path to 95 % over the better peer's
for each world and seed, the three largest semantic confusions of each run (report.json's
`semantic_errors`), and writes the table to OUT/table.md and a plot of coverage against path
length per world (OUT/coverage_vs_path.png, one line per seed and strategy).

A floor plan's seed draws the robot's start, the furnishing and the room categories; the
default world's seed draws only the start (0 is the building's own), so one seed is one start of
a chaotic process: with several seeds the bench also prints, per world, each strategy's mean path to
95 % over the seeds that every strategy completed, and the ratio of those means. `--jobs N`
runs N missions at once (spawned processes): the paths are the same as one at a time, but the
wall times are then not the targets' figure. Each mission's folder holds its config.yaml, so
`semantic-explorer run --resume` continues it; a rerun replaces the folder of the same world,
seed and strategy, and refuses one that holds no mission.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from functools import partial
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


Run = tuple[str, int, str]
"""(world spec, seed, strategy) of one mission."""


def _run(run: Run, max_sim_time_s: float, out: Path) -> dict:  # type: ignore[type-arg]
    """The report of one mission, its outputs in out/WORLD/seed_S/STRATEGY (an earlier mission
    there replaced)."""
    from mission.app import SimMission, run_sim_mission
    from mission.out_folder import start_new_out
    from trees.exploration import TreeParams

    world, seed, strategy = run
    params = TreeParams()
    params = replace(params, exploration=replace(params.exploration, strategy=strategy))
    mission = SimMission(world=world, seed=seed, params=params, max_sim_time_s=max_sim_time_s)
    folder = out / _run_dir(run)
    return run_sim_mission(
        mission, folder, progress=None, on_start=lambda: start_new_out(folder, mission)
    )


def _run_dir(run: Run) -> Path:
    world, seed, strategy = run
    return Path(_short(world)) / f"seed_{seed}" / strategy


def _seeds(text: str) -> list[int]:
    """The seeds of `--seeds` (comma-separated integers ≥ 0); one-line error otherwise."""
    try:
        seeds = [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds {text!r} must be integers like 0,1,2") from None
    if any(v < 0 for v in seeds) or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"seeds {text!r} must be distinct and ≥ 0")
    return seeds


def _run_all(runs: list[Run], jobs: int, max_sim_time_s: float, out: Path) -> list[dict]:  # type: ignore[type-arg]
    """The reports of `runs`, in order, `jobs` missions at a time."""
    if jobs == 1:
        return [_run(r, max_sim_time_s, out) for r in runs]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(jobs, mp_context=context) as pool:
        return list(pool.map(partial(_run, max_sim_time_s=max_sim_time_s, out=out), runs))


def _check_folders(order: list[Run], out: Path) -> None:
    """SystemExit, before any mission, when two runs would share a folder or a run's folder
    holds something that is no mission's (such as a bench folder from before config.yaml)."""
    from mission.out_folder import holds_mission

    folders: dict[Path, Run] = {}
    for run in order:
        folder = out / _run_dir(run)
        if folder in folders:
            raise SystemExit(f"bench.mission: {folders[folder]} and {run} would share {folder}")
        folders[folder] = run
        if folder.is_dir() and any(folder.iterdir()) and not holds_mission(folder):
            raise SystemExit(
                f"bench.mission: {folder} is not empty and holds no mission with its "
                "config.yaml (a bench folder from before they had one?): give another --out"
            )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--worlds", default=",".join(WORLDS))
    ap.add_argument("--strategies", default="utility,nearest,explore_lite")
    ap.add_argument("--seeds", type=_seeds, default=[0])
    ap.add_argument("--jobs", type=int, choices=range(1, 17), default=1, metavar="N")
    ap.add_argument("--max-sim-time", type=float, default=7200.0)
    ap.add_argument("--out", default="out/bench_mission")
    args = ap.parse_args(argv)
    out = Path(args.out)
    worlds, strategies = args.worlds.split(","), args.strategies.split(",")
    order = [(w, seed, s) for w in worlds for seed in args.seeds for s in strategies]
    _check_folders(order, out)  # before the first mission, not hours later
    runs = dict(zip(order, _run_all(order, args.jobs, args.max_sim_time, out), strict=True))
    rows = []
    for (world, seed, strategy), report in runs.items():
        t90, t95 = report["t90_s"], report["t95_s"]
        rows.append(
            f"| {_short(world)} | {seed} | {strategy} | {report['coverage']:.3f} | "
            f"{report['semantic_accuracy']:.3f} | {report['collisions']} | "
            f"{report['termination_reason']} | {report['wall_time_s']:.0f} | "
            f"{report['cpu_time_s']:.0f} | "
            f"{report['path_length_m']:.1f} | {t90 if t90 is None else round(t90)} | "
            f"{t95 if t95 is None else round(t95)} | {_m(report['path_to_90_m'])} | "
            f"{_m(report['path_to_95_m'])} |"
        )
    header = (
        "| world | seed | strategy | coverage | semantic acc. | collisions | termination | wall s "
        "| CPU s | path m | T90 s | T95 s | path to 90 % m | path to 95 % m |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    table = header + "\n" + "\n".join(rows)
    print(table)
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(table + "\n")
    print(
        "\ntargets: coverage ≥ 0.95, semantic accuracy ≥ 0.90, no collisions, no_frontiers, "
        "≤ 180 s wall per world; utility path ≤ 0.9 × the better peer's"
    )
    if args.jobs > 1:
        print(f"({args.jobs} missions ran at once: the wall times are not the targets' figure)")
    for world in worlds:
        for seed in args.seeds:
            print(f"{_short(world)} seed {seed}: {_ratio_line(runs, world, [seed])}")
        if len(args.seeds) > 1:
            print(f"{_short(world)} mean over seeds: {_ratio_line(runs, world, args.seeds)}")
    for (world, seed, strategy), report in runs.items():
        errors = ", ".join(
            f"{e['truth']} painted {e['painted']} {100 * e['fraction']:.1f} %"
            for e in report["semantic_errors"][:3]
        )
        print(
            f"{_short(world)} seed {seed} {strategy}: largest semantic confusions: "
            f"{errors or 'none'}"
        )
    _plot(runs, out / "coverage_vs_path.png")


PEERS = ("nearest", "explore_lite")


def _ratio_line(runs: dict[Run, dict], world: str, seeds: list[int]) -> str:  # type: ignore[type-arg]
    """utility's mean path to 95 % over the better peer's mean, on the seeds where utility and
    every peer that ran reached 95 % (each mean over those seeds), or why there is none."""
    ran = [s for s in PEERS if all((world, seed, s) in runs for seed in seeds)]
    if not ran or not all((world, seed, "utility") in runs for seed in seeds):
        return "utility and a peer were not both run: no path ratio"
    done = [
        seed
        for seed in seeds
        if all(runs[(world, seed, s)]["path_to_95_m"] is not None for s in ("utility", *ran))
    ]
    if not done:
        return "not every strategy reached 95 %: no path ratio"

    def mean(strategy: str) -> float:
        return sum(runs[(world, seed, strategy)]["path_to_95_m"] for seed in done) / len(done)

    peer = min(ran, key=mean)
    over = "" if len(done) == len(seeds) else f" (seeds {done}: the others missed 95 %)"
    return (
        f"utility path to 95 % {mean('utility'):.1f} m / better peer's ({peer}) "
        f"{mean(peer):.1f} m = {mean('utility') / mean(peer):.2f}{over}"
    )


def _plot(runs: dict[Run, dict], path: Path) -> None:  # type: ignore[type-arg]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    worlds = sorted({w for w, _, _ in runs})
    strategies = sorted({s for _, _, s in runs})
    colours = {s: f"C{i}" for i, s in enumerate(strategies)}
    fig, axes = plt.subplots(1, len(worlds), figsize=(5 * len(worlds), 4), squeeze=False)
    for ax, world in zip(axes[0], worlds, strict=True):
        for strategy in strategies:
            traces = [
                r["coverage_trace"] for (w, _, s), r in runs.items() if (w, s) == (world, strategy)
            ]
            for i, trace in enumerate(traces):
                label = strategy if i == 0 else None
                ax.plot(trace["path_m"], trace["coverage"], colours[strategy], label=label)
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

"""Benchmark of perception: panorama stitching against OpenCV's cv2.Stitcher, side by side.

    python -m bench.perception [--panoramas 40] [--sim-places 12] [--prior-noise-deg 1.5]
                               [--classify-places 20] [--model M]

For each panorama it times our ORB stitcher (and its `known` mode) and cv2.Stitcher in
PANORAMA mode on the same 8 views at 320×240, and counts the panoramas whose every seam lies
within 2 px of the true offset. Data: views cut from synthetic 360° strips (truth exact),
and — when the simulator is installed — captures made with `semantic-explorer sim capture`
in a temporary folder (truth: the yaws in capture.json). Our stitcher gets the true yaws
plus a uniform error of ±prior-noise-deg per view as its prior, as odometry would give.

Then it times classifying one place (its 8 views, preprocessing included) with the shipped
model (or --model) in torch and in onnxruntime side by side, on the simulator captures (or the
synthetic views when the simulator is missing), with --threads threads.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

# Run as `python bench/perception.py`, this file's folder comes first on sys.path and its
# name would shadow the `perception` package.
if sys.path and Path(sys.path[0]).resolve() == Path(__file__).resolve().parent:
    sys.path.pop(0)

from perception.cylindrical import view_from_strip  # noqa: E402
from perception.sensors import CameraIntrinsics  # noqa: E402
from perception.stitching import stitch_views  # noqa: E402
from perception.views import view_yaws_rad  # noqa: E402

TOLERANCE_PX = 2.0
K_DEFAULT = CameraIntrinsics.from_fov(320, 240, 58.0)


@dataclass(frozen=True)
class Place:
    """The 8 views of one place with their true yaws [rad] and intrinsics."""

    name: str
    views: list[np.ndarray]
    yaws_rad: np.ndarray
    intrinsics: CameraIntrinsics


@dataclass
class Tally:
    """Per method: times [s], panoramas with every seam within tolerance, seams within it."""

    times_s: list[float] = field(default_factory=list)
    panoramas_ok: int = 0
    seams_ok: int = 0
    seams: int = 0
    extra: list[float] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    statuses: dict[int, int] = field(default_factory=dict)

    def line(self, name: str, n: int) -> str:
        ms = sorted(1000.0 * t for t in self.times_s)
        p90 = ms[min(len(ms) - 1, int(0.9 * len(ms)))]
        return (
            f"  {name:<22} {statistics.median(ms):8.1f} {p90:8.1f}   "
            f"{self.panoramas_ok:4d}/{n:<4d} ({100.0 * self.panoramas_ok / n:5.1f} %)   "
            f"{self.seams_ok:4d}/{self.seams:<4d}"
        )


def scene_strip(rng: np.random.Generator, width: int, height: int = 300) -> np.ndarray:
    """A 360° indoor-like strip: a shaded wall, a floor band, furniture-like boxes, posters
    with text, lines and sensor-like noise."""
    wall = rng.integers(90, 200, 3).astype(np.float32)
    shade = np.linspace(0.75, 1.05, height, dtype=np.float32)[:, None, None]
    strip = np.ascontiguousarray(np.broadcast_to(wall * shade, (height, width, 3)).astype(np.uint8))
    floor = tuple(int(v) for v in rng.integers(40, 160, 3))
    cv2.rectangle(strip, (0, int(height * 0.62)), (width, height), floor, -1)
    for _ in range(int(rng.integers(60, 160))):
        colour = tuple(int(v) for v in rng.integers(0, 256, 3))
        x, y = int(rng.integers(0, width)), int(rng.integers(0, height))
        kind = int(rng.integers(0, 4))
        if kind == 0:
            corner = (x + int(rng.integers(10, 90)), y + int(rng.integers(10, 90)))
            cv2.rectangle(strip, (x, y), corner, colour, -1)
        elif kind == 1:
            cv2.circle(strip, (x, y), int(rng.integers(4, 25)), colour, -1)
        elif kind == 2:
            end = (x + int(rng.integers(-60, 60)), y + int(rng.integers(-90, 90)))
            cv2.line(strip, (x, y), end, colour, int(rng.integers(1, 4)))
        else:
            text = "".join(chr(int(c)) for c in rng.integers(65, 91, int(rng.integers(3, 8))))
            scale = float(rng.uniform(0.4, 1.0))
            cv2.putText(strip, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1)
    noise = rng.normal(0.0, 3.0, strip.shape)
    return np.clip(strip + noise, 0, 255).astype(np.uint8)


def synthetic_places(n: int, seed: int) -> list[Place]:
    """n places cut from random strips, each view with a ±1.5° yaw error of its own."""
    rng = np.random.default_rng(seed)
    k = K_DEFAULT
    width = int(round(2.0 * math.pi * k.fx))
    places = []
    for i in range(n):
        strip = scene_strip(rng, width)
        yaws = view_yaws_rad(start_yaw_rad=float(rng.uniform(-math.pi, math.pi)))
        yaws = yaws + np.radians(rng.uniform(-1.5, 1.5, yaws.size))
        views = [view_from_strip(strip, 150.0, k.fy, k, float(y)) for y in yaws]
        places.append(Place(f"synthetic {i}", views, yaws, k))
    return places


def read_capture(folder: Path) -> Place:
    """A capture folder written by `semantic-explorer sim capture`."""
    doc = json.loads((folder / "capture.json").read_text())
    k = CameraIntrinsics(**doc["intrinsics"])
    views = []
    for view in doc["views"]:
        bgr = cv2.imread(str(folder / view["rgb"]), cv2.IMREAD_COLOR)
        if bgr is None:
            raise OSError(f"cannot read {folder / view['rgb']}")
        views.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    yaws = np.array([view["yaw_rad"] for view in doc["views"]])
    return Place(f"{folder.name} ({doc['category']})", views, yaws, k)


def sim_places(n: int, tmp: Path) -> list[Place]:
    """Up to n captures at room centres of generated office worlds, via the CLI."""
    exe = shutil.which("semantic-explorer")
    if n <= 0 or exe is None or importlib.util.find_spec("mission.backends.sim.capture") is None:
        return []
    places: list[Place] = []
    seed = 0
    while len(places) < n and seed < 20:
        seed += 1
        world = f"office:{seed}"
        show = tmp / f"world_{seed}"
        run = subprocess.run(
            [exe, "sim", "show", "--world", world, "--out", str(show)],
            capture_output=True,
            text=True,
            check=False,
        )
        if run.returncode != 0:
            continue
        rooms = json.loads((show / "world.json").read_text())["rooms"]
        for room in rooms:
            if len(places) >= n:
                break
            x0, y0, x1, y1 = room["bbox_m"]
            out = tmp / f"capture_{seed}_{room['id']}"
            cmd = [
                exe,
                "sim",
                "capture",
                "--world",
                world,
                "--x",
                f"{(x0 + x1) / 2 + 0.3:.3f}",
                "--y",
                f"{(y0 + y1) / 2 + 0.2:.3f}",
                "--out",
                str(out),
            ]
            if subprocess.run(cmd, capture_output=True, check=False).returncode == 0:
                places.append(read_capture(out))  # a position in furniture is refused: skip
    return places


def true_shift_px(place: Place, left: int, right: int) -> float:
    return place.intrinsics.fx * ((place.yaws_rad[left] - place.yaws_rad[right]) % (2 * math.pi))


def run_ours(place: Place, prior: np.ndarray, mode: str, tally: Tally) -> None:
    start = time.perf_counter()
    panorama = stitch_views(place.views, place.intrinsics, prior, mode=mode)  # type: ignore[arg-type]
    tally.times_s.append(time.perf_counter() - start)
    errors = [
        abs(s.dx_px - true_shift_px(place, s.left_view, s.right_view)) for s in panorama.seams
    ]
    ok = [e <= TOLERANCE_PX for e in errors]
    tally.panoramas_ok += all(ok)
    tally.seams_ok += sum(ok)
    tally.seams += len(ok)
    tally.extra.append(float(panorama.n_fallback))


def _yaw_of(rotation: np.ndarray) -> float:
    """Rotation about the camera's vertical (y) axis of a 3×3 rotation [rad]."""
    return math.atan2(float(rotation[0, 2]), float(rotation[2, 2]))


def run_opencv(place: Place, tally: Tally) -> None:
    """cv2.Stitcher (PANORAMA): a seam counts when both views are in its panorama and their
    relative yaw from its camera estimates is within the tolerance of the truth."""
    stitcher = cv2.Stitcher.create(cv2.Stitcher_PANORAMA)
    bgr = [cv2.cvtColor(v, cv2.COLOR_RGB2BGR) for v in place.views]
    start = time.perf_counter()
    try:
        status, _ = stitcher.stitch(bgr)
    except cv2.error as err:  # OpenCV 5.1's stitcher asserts on some inputs: a failure
        status = -1
        tally.errors.append(str(err).strip().splitlines()[-1])
    tally.statuses[int(status)] = tally.statuses.get(int(status), 0) + 1
    tally.times_s.append(time.perf_counter() - start)
    n = len(place.views)
    seams_ok = 0
    combined = 0
    if status == cv2.Stitcher_OK:
        component = [int(i) for i in np.asarray(stitcher.component()).ravel()]
        combined = len(component)
        cameras = stitcher.cameras()
        rotation = {
            view: np.asarray(cam.R, dtype=np.float64)
            for view, cam in zip(component, cameras, strict=True)
        }
        order = np.argsort(np.mod(place.yaws_rad[0] - place.yaws_rad, 2 * math.pi))
        for j in range(n):
            a, b = int(order[j]), int(order[(j + 1) % n])
            if a in rotation and b in rotation:
                relative = rotation[a].T @ rotation[b]
                miss_px = abs(
                    abs(_yaw_of(relative)) * place.intrinsics.fx - true_shift_px(place, a, b)
                )
                seams_ok += miss_px <= TOLERANCE_PX
    tally.panoramas_ok += seams_ok == n
    tally.seams_ok += seams_ok
    tally.seams += n
    tally.extra.append(float(combined))


def bench(places: list[Place], label: str, noise_deg: float, rng: np.random.Generator) -> None:
    if not places:
        return
    orb, known, exact, opencv = Tally(), Tally(), Tally(), Tally()
    for place in places:
        prior = place.yaws_rad + np.radians(rng.uniform(-noise_deg, noise_deg, place.yaws_rad.size))
        run_ours(place, prior, "orb", orb)
        run_ours(place, prior, "known", known)
        run_ours(place, place.yaws_rad, "orb", exact)
        run_opencv(place, opencv)
    n = len(places)
    print(
        f"\n{label}: {n} panoramas of 8 views at "
        f"{places[0].intrinsics.width}x{places[0].intrinsics.height}, prior yaw error "
        f"±{noise_deg}° per view"
    )
    print(
        f"  {'method':<22} {'ms med':>8} {'ms p90':>8}   all seams ≤ {TOLERANCE_PX:g} px"
        f"      seams ≤ {TOLERANCE_PX:g} px"
    )
    print(orb.line("ours, orb", n) + f"   fallback seams/pano {statistics.mean(orb.extra):.2f}")
    print(known.line("ours, known (prior)", n))
    print(
        exact.line("ours, orb, exact prior", n)
        + f"   fallback seams/pano {statistics.mean(exact.extra):.2f}"
    )
    print(
        opencv.line("cv2.Stitcher PANORAMA", n)
        + f"   views combined: mean {statistics.mean(opencv.extra):.1f} of 8"
    )
    print(
        f"  cv2.Stitcher status counts (0 = OK, 1 = need more images, 3 = camera adjust "
        f"failed, -1 = raised): {dict(sorted(opencv.statuses.items()))}"
    )
    if opencv.errors:
        print(f"  cv2.Stitcher raised on {len(opencv.errors)} of {n}: {opencv.errors[0]}")
    ratio = statistics.median(opencv.times_s) / statistics.median(orb.times_s)
    print(f"  cv2.Stitcher / ours (orb) median time: {ratio:.1f}x")


def bench_classify(places: list[Place], model: Path, threads: int, repeats: int) -> None:
    """Per-place classify time [ms] in torch and onnxruntime, and whether they agree."""
    import torch

    from perception.classifier.classifier import PlaceClassifier

    if not places:
        return
    torch.set_num_threads(threads)
    runtimes = {
        name: PlaceClassifier(model, runtime=name, threads=threads) for name in ("torch", "onnx")
    }
    times: dict[str, list[float]] = {name: [] for name in runtimes}
    labels: dict[str, list[str]] = {name: [] for name in runtimes}
    for clf in runtimes.values():
        clf.classify(views=places[0].views)  # warm-up: allocations, ONNX graph optimisation
    for _ in range(repeats):
        for place in places:
            for name, clf in runtimes.items():
                start = time.perf_counter()
                result = clf.classify(views=place.views)
                times[name].append(time.perf_counter() - start)
                labels[name].append(result.label)
    agree = sum(a == b for a, b in zip(labels["torch"], labels["onnx"], strict=True))
    size = places[0].intrinsics
    print(
        f"\nclassify one place: {len(places)} places x {repeats}, 8 views at "
        f"{size.width}x{size.height}, {threads} threads, model {model.name}; target <= 80 ms"
    )
    print(f"  {'runtime':<22} {'ms med':>8} {'ms p90':>8}")
    for name in runtimes:
        ms = sorted(1000.0 * t for t in times[name])
        print(f"  {name:<22} {statistics.median(ms):8.1f} {ms[int(0.9 * (len(ms) - 1))]:8.1f}")
    ratio = statistics.median(times["torch"]) / statistics.median(times["onnx"])
    print(
        f"  torch / onnxruntime median time: {ratio:.2f}x; same label {agree}/{len(labels['onnx'])}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--panoramas", type=int, default=40, help="synthetic panoramas")
    parser.add_argument("--sim-places", type=int, default=12, help="simulator captures (0: none)")
    parser.add_argument("--prior-noise-deg", type=float, default=1.5)
    parser.add_argument("--threads", type=int, default=2, help="OpenCV threads")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--classify-places", type=int, default=20, help="places to classify")
    parser.add_argument("--classify-repeats", type=int, default=2)
    parser.add_argument("--model", type=Path, help="classifier (default: the shipped model)")
    args = parser.parse_args()
    cv2.setNumThreads(args.threads)
    rng = np.random.default_rng(args.seed)
    print(
        f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads; target: every seam within "
        f"{TOLERANCE_PX:g} px in >= 98 % of panoramas, <= 60 ms per panorama"
    )
    synthetic = synthetic_places(args.panoramas, args.seed)
    bench(synthetic, "synthetic strips", args.prior_noise_deg, rng)
    with tempfile.TemporaryDirectory(prefix="bench_stitch_") as tmp:
        places = sim_places(max(args.sim_places, args.classify_places), Path(tmp))
        if args.sim_places > 0 and not places:
            print("\nsimulator: not available (no `semantic-explorer sim capture`), skipped")
        bench(
            places[: args.sim_places],
            "simulator captures (office worlds, room centres)",
            args.prior_noise_deg,
            rng,
        )
    if args.classify_places > 0:
        from perception.classifier.shipped_model import shipped_model_path

        chosen = (places or synthetic)[: args.classify_places]
        with tempfile.TemporaryDirectory(prefix="bench_classify_") as tmp:
            # a copy, so that the ONNX export made on first use lands in the temporary folder
            model = Path(tmp) / (args.model or shipped_model_path()).name
            shutil.copyfile(args.model or shipped_model_path(), model)
            bench_classify(chosen, model, args.threads, args.classify_repeats)


if __name__ == "__main__":
    main()

"""Benchmarks (not tests): servo-loop throughput.

    python scripts/bench.py [--repeats 5] [--iterations 400] [--json] [--first-run [SCENARIO...]]

``cold_first_run_<scenario>_s`` / ``warm_run_<scenario>_s`` (``--first-run``): ``legvs run``
as a whole process with an empty kernel cache, then again with the cache it filled, side by
side (the first run compiles what it needs once).

``kinematic_it_per_s``: the free-flying servo loop on the paper's four-point quadrilateral
(projection, moments, ``legendre`` features with their exact interaction matrix, servo law,
``exp6`` integration, the per-iteration record and the batched pose errors and condition
numbers at the end), median of ``--repeats`` runs of ``simulate_kinematic``. The
target is >= 12,000 it/s on the 2-core CI machine. ``kinematic_*_us`` break one iteration
down by stage (medians of many calls; kernels compiled beforehand).

``batched_it_per_s``: run-iterations per second of the batched free-flying loop
(:mod:`legvs.loop.batched`, ``legendre`` on the quadrilateral, 600 iterations per run, no
early stop) over ``--batched-workers`` processes (default 2) with ``--batched-runs`` runs
each, wall clock including the processes' start and the goal binding; median of
``--repeats``. ``batched_geometric_it_per_s``: the same with the geometric set. The
target is >= 500,000 on 2 cores. ``batched_cpu_us``: CPU time per run-iteration
of the batched ``legendre`` loop in this process (16 runs of 600), best of 10: unlike the
wall-clock rates it hardly moves when other jobs share the cores. ``batched_pool_start_ms``,
``batched_worker_wall_ms``, ``batched_pool_end_ms``, ``batched_worker_cpu_us``: where the
wall clock of ``batched_it_per_s`` went (see :func:`batched_rate`).

``mujoco_640x480_it_per_s`` and ``mujoco_320x240_it_per_s``: the eye-in-hand closed loop in
wall-clock time (render, segmentation, moments, features, servo law, Pinocchio's damped
least squares, 1/30 s of MuJoCo physics), from the ER2-like start. ``mujoco_*_ms`` break one
iteration down by stage at the start pose (target >= 150 it/s at 640x480).

``mujoco_region_640x480_it_per_s``: the dense-target loop of ``scenarios/region.yaml`` (the
printed pentagon rendered at 2x and measured by grey-level moments), 150 iterations from
its start, the target tracked in a region of interest; ``_full_frame_it_per_s`` the same
loop rendering every frame in full, interleaved with it (target >= 100 it/s).

``photo_kinematic_451x300_it_per_s``: ``scenarios/texture.yaml`` on the free-flying camera
with a 451x300 photograph as ``target.image`` (``studies/photo_texture.py``'s test photo,
about 257,000 jump edges, exact moments summed by grid lines), 150 iterations from its
start, everything included (the arm on the same scenario: ``python scripts/photo_texture.py``).

``scene_kinematic_320x240_it_per_s`` and ``scene_mujoco_640x480_it_per_s``: the textured
scene (``scenarios/sim_scene.yaml`` and ``scene.yaml``, the 1.2 m poster, ``legendre`` on
weighted photometric moments) from its start, everything included: the free-flying camera
warping the poster through the plane's homography at 320x240, and the arm rendering it in
MuJoCo at 640x480 (targets >= 300 and >= 100 it/s). ``scene_*_ms`` break one iteration down
(render or warp, measure, features and law).

The benchmark times legvs's stages one by one (the servo law's solve, the integration, the
batched loop, the arm's backend), so it imports their modules, not only the public API
(``tests/studies/test_public_api.py`` exempts it, and ``cluster_bench.py`` and
``scaling_bench.py``, which time the sweep's table and cluster machinery).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import time
from pathlib import Path

import numpy as np

from legvs.control.law import ServoLaw, servo
from legvs.core.geometry import integrate
from legvs.core.kernel import set_jit
from legvs.features import make_feature_set
from legvs.loop.runner import (
    DEFAULT_INTRINSICS,
    RunConfig,
    bind_goal,
    desired_state,
    run_loop,
    simulate_kinematic,
)
from legvs.robot.assets import robot_description
from legvs.sim.kinematic import FreeFlyingCamera
from legvs.sim.models import T_WO_DEFAULT, CameraModel, TargetModel
from legvs.targets import QUADRILATERAL, PointsTarget, desired_pose, offset_pose

ROOT = Path(__file__).resolve().parents[1]


def kinematic_rate(features: str, iterations: int) -> float:
    tg = PointsTarget(QUADRILATERAL)
    T0 = offset_pose(tg, desired_pose(tg), [0.1, -0.1, -0.3], [15, -10, 30])
    # feature_tol 0: never stops early, so every run does exactly `iterations` iterations
    cfg = RunConfig(dt=0.01, max_iterations=iterations, feature_tol=1e-300)
    t = time.perf_counter()
    tr = simulate_kinematic(make_feature_set(features), tg, T0, ServoLaw(), cfg)
    return tr.iterations / (time.perf_counter() - t)


def _batch_worker(features: str, runs: int, iterations: int) -> int:
    """One worker of :func:`batched_rate`: ``runs`` runs of ``iterations``; returns the count."""
    from legvs.loop.batched import simulate_batch

    tg = PointsTarget(QUADRILATERAL)
    Ts = desired_pose(tg)
    rng = np.random.default_rng(runs)
    starts = [
        offset_pose(
            tg, Ts, np.array([0.1, -0.1, -0.3]) + rng.uniform(-0.01, 0.01, 3), [15, -10, 30]
        )
        for _ in range(runs)
    ]
    cfg = RunConfig(dt=0.01, max_iterations=iterations, feature_tol=1e-300)
    return sum(
        r.iterations for r in simulate_batch(make_feature_set(features), tg, starts, config=cfg)
    )


def _timed_batch_worker(
    features: str, runs: int, iterations: int
) -> tuple[int, float, float, float]:
    """:func:`_batch_worker` with its CPU time [s] and its start and end (``time.time()``)."""
    t0, c0 = time.time(), time.process_time()
    n = _batch_worker(features, runs, iterations)
    return n, time.process_time() - c0, t0, time.time()


def batched_rate(
    features: str,
    workers: int,
    runs: int,
    iterations: int = 600,
    breakdown: dict[str, float] | None = None,
) -> float:
    """Run-iterations per second of the batched loop on ``workers`` processes.

    ``breakdown``, when given, receives where the wall clock went: the pool's start (until
    the last worker begins), the slowest worker's own wall clock, the pool's end (after the
    last worker is done) [ms], and the workers' CPU time per run-iteration [us] (goal
    binding and start draws included): ``workers / batched_worker_cpu_us`` is the rate two
    uncontended cores would give.
    """
    from concurrent.futures import ProcessPoolExecutor

    t = time.perf_counter()
    w0 = time.time()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        res = list(
            pool.map(
                _timed_batch_worker, [features] * workers, [runs] * workers, [iterations] * workers
            )
        )
        done = sum(r[0] for r in res)
    rate = done / (time.perf_counter() - t)
    if breakdown is not None:
        w1 = time.time()
        breakdown["batched_pool_start_ms"] = 1e3 * (max(r[2] for r in res) - w0)
        breakdown["batched_worker_wall_ms"] = 1e3 * max(r[3] - r[2] for r in res)
        breakdown["batched_pool_end_ms"] = 1e3 * (w1 - max(r[3] for r in res))
        breakdown["batched_worker_cpu_us"] = 1e6 * sum(r[1] for r in res) / done
    return rate


def batched_cpu_us(features: str, runs: int = 16, repeats: int = 10) -> float:
    """CPU time per run-iteration of :func:`_batch_worker` in this process [us], best of
    ``repeats`` (includes the goal binding and the start draws, about 1 % here)."""
    best = float("inf")
    for _ in range(repeats):
        t = time.thread_time()
        n = _batch_worker(features, runs, 600)
        best = min(best, 1e6 * (time.thread_time() - t) / n)
    return best


def kinematic_stages(features: str) -> dict[str, float]:
    """Median cost of each stage of one free-flying iteration [us]."""
    tg = PointsTarget(QUADRILATERAL)
    goal = desired_state(make_feature_set(features), tg, DEFAULT_INTRINSICS)
    T0 = offset_pose(tg, desired_pose(tg), [0.1, -0.1, -0.3], [15, -10, 30])
    cam = FreeFlyingCamera(tg, T0, DEFAULT_INTRINSICS, goal.features.moment_order())
    obs = cam.observe()
    fv = goal.features.evaluate(obs.moments, obs.plane)
    law = ServoLaw()
    v = servo(fv.error(goal.s_star), fv.L, goal.L_star, law).v_c
    stages = {
        "observe": cam.observe,
        "features": lambda: goal.features.evaluate(obs.moments, obs.plane),
        "control": lambda: servo(fv.error(goal.s_star), fv.L, goal.L_star, law),
        "step": lambda: integrate(T0, v, 0.01),
    }
    return {f"kinematic_{k}_us": 1e3 * stage_ms(fn, 2000) for k, fn in stages.items()}


def stage_ms(fn, n: int = 50) -> float:
    """Median of ``n`` calls [ms]."""
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def mujoco_rate(width: int, height: int, iterations: int, repeats: int) -> dict[str, float]:
    from legvs.sim.gl import use_gl

    use_gl()  # headless, before MuJoCo is imported
    from legvs.sim.mujoco import make_eye_in_hand

    tm = TargetModel(PointsTarget(QUADRILATERAL), T_WO_DEFAULT)
    features = make_feature_set("legendre")
    sim = make_eye_in_hand(
        robot_description("ur5"), CameraModel(width, height), tm, features.moment_order()
    )
    Ts = desired_pose(tm.target)
    T0 = offset_pose(tm.target, Ts, [0.1, -0.1, -0.3], [15, -10, 30])
    q_star = sim.arm.inverse_kinematics(tm.T_wo * Ts)
    sim.reset(q_star)
    goal = bind_goal(features, sim.observe(noisy=False), sim.T_wc)
    q0 = sim.arm.inverse_kinematics(tm.T_wo * T0, seeds=[q_star])
    cfg = RunConfig(dt=1 / 30, max_iterations=iterations, feature_tol=1e-300)
    rates = []
    for _ in range(repeats):
        sim.reset(q0)
        t = time.perf_counter()
        tr = run_loop(sim, goal, ServoLaw(), cfg)
        rates.append(tr.iterations / (time.perf_counter() - t))

    sim.reset(q0)
    rgb = sim.render()
    obs = sim.observe()
    fv = goal.features.evaluate(obs.moments, obs.plane)
    v = servo(fv.error(goal.s_star), fv.L, goal.L_star, ServoLaw()).v_c
    key = f"mujoco_{width}x{height}"

    def features_control() -> None:
        f = goal.features.evaluate(obs.moments, obs.plane)
        servo(f.error(goal.s_star), f.L, goal.L_star, ServoLaw())

    res = {
        f"{key}_it_per_s": statistics.median(rates),
        f"{key}_render_ms": stage_ms(sim.render),
        f"{key}_segment_ms": stage_ms(lambda: sim.detect(rgb)),
        f"{key}_features_control_ms": stage_ms(features_control),
        f"{key}_robot_ms": stage_ms(lambda: sim.arm.joint_velocities(sim.q, v, 1 / 30)),
        f"{key}_robot_physics_ms": stage_ms(lambda: sim.step(np.zeros(6), 1 / 30)),
    }
    sim.close()
    return res


def mujoco_region_rate(iterations: int, repeats: int, supersample: int = 2) -> dict[str, float]:
    """The dense-target closed loop of ``scenarios/region.yaml`` (textured pentagon, 2x
    supersampled, grey-level moments), everything included, from its ER2-like start: the
    target tracked in a region of interest (``EyeInHand.observe``), and (``_full_frame``)
    every frame rendered in full."""
    from legvs.loop.runner import teach
    from legvs.runs import build
    from legvs.scenario import spec as scenario
    from legvs.sim.gl import use_gl

    use_gl()
    sc = scenario.load(ROOT / "scenarios" / "region.yaml")
    camera = dataclasses.replace(sc.camera, supersample=supersample)
    control = dataclasses.replace(sc.control, max_iterations=iterations, feature_tol=1e-300)
    sc = dataclasses.replace(sc, camera=camera, control=control)
    exp = build.prepare(sc, "region.yaml")
    backend = exp.plan.build(exp.features.moment_order())
    goal = teach(backend, exp.features, exp.plan.goal)
    rates: dict[bool, list[float]] = {True: [], False: []}
    for _ in range(repeats):
        for roi in (True, False):  # interleaved: the machine's load hits both alike
            backend.roi = roi
            backend.reset(exp.plan.start)
            t = time.perf_counter()
            tr = run_loop(backend, goal, exp.law, exp.config)
            rates[roi].append(tr.iterations / (time.perf_counter() - t))
    backend.roi = True
    backend.reset(exp.plan.start)
    backend.observe()
    frame, window = backend.render(), backend.next_window
    key = "mujoco_region_640x480"
    res = {
        f"{key}_it_per_s": statistics.median(rates[True]),
        f"{key}_full_frame_it_per_s": statistics.median(rates[False]),
        f"{key}_render_ms": stage_ms(backend.render),
        f"{key}_render_window_ms": stage_ms(lambda: backend.render(window=window)),
        f"{key}_measure_ms": stage_ms(lambda: backend.detect(frame)),
    }
    backend.close()
    return res


def photo_rate(iterations: int, repeats: int) -> dict[str, float]:
    """The free-flying camera on a printed photograph (module docstring), median of runs."""
    import tempfile

    from legvs.loop.runner import teach
    from legvs.runs import build
    from legvs.scenario import spec as scenario
    from studies.photo_texture import write_photo

    sc = scenario.load(ROOT / "scenarios" / "texture.yaml")
    control = dataclasses.replace(sc.control, max_iterations=iterations, feature_tol=1e-300)
    with tempfile.TemporaryDirectory() as tmp:
        target = dataclasses.replace(sc.target, image=str(write_photo(Path(tmp))))
        sc = dataclasses.replace(sc, backend="kinematic", target=target, control=control)
        exp = build.prepare(sc, "texture.yaml")
    backend = exp.plan.build(exp.features.moment_order())
    goal = teach(backend, exp.features, exp.plan.goal)
    rates = []
    for _ in range(repeats):
        backend.reset(exp.plan.start)
        t = time.perf_counter()
        tr = run_loop(backend, goal, exp.law, exp.config)
        rates.append(tr.iterations / (time.perf_counter() - t))
    return {"photo_kinematic_451x300_it_per_s": statistics.median(rates)}


def scene_rates(iterations: int, repeats: int) -> dict[str, float]:
    """The textured-scene loops (module docstring), medians of ``repeats`` runs each."""
    from legvs.sim.gl import use_gl

    use_gl()
    res = scene_rate("sim_scene", "scene_kinematic_320x240", iterations, repeats)
    res.update(scene_rate("scene", "scene_mujoco_640x480", iterations, repeats))
    return res


def scene_rate(name: str, key: str, iterations: int, repeats: int) -> dict[str, float]:
    """One textured-scene loop: its rate and its stages at the start pose."""
    from legvs.loop.runner import teach
    from legvs.moments.planar import plane_homography
    from legvs.runs import build
    from legvs.scenario import spec as scenario
    from legvs.vision.config import VisionConfig

    sc = scenario.load(ROOT / "scenarios" / f"{name}.yaml")
    control = dataclasses.replace(sc.control, max_iterations=iterations, feature_tol=1e-300)
    exp = build.prepare(dataclasses.replace(sc, control=control), f"{name}.yaml")
    backend = exp.plan.build(exp.features.moment_order())
    goal = teach(backend, exp.features, exp.plan.goal)
    rates = []
    for _ in range(repeats):
        backend.reset(exp.plan.start)
        t = time.perf_counter()
        tr = run_loop(backend, goal, exp.law, exp.config)
        rates.append(tr.iterations / (time.perf_counter() - t))
    res = {f"{key}_it_per_s": statistics.median(rates)}
    backend.reset(exp.plan.start)
    obs = backend.observe()
    target, intr, order = exp.target, backend.intrinsics, exp.features.moment_order()
    if sc.backend == "kinematic":
        H = plane_homography(backend.T_wc.inverse())
        frame = target.render(H)
        res[f"{key}_render_ms"] = stage_ms(lambda: target.render(H))
    else:
        frame = backend.render()
        res[f"{key}_render_ms"] = stage_ms(backend.render)
    res[f"{key}_measure_ms"] = stage_ms(lambda: target.measure(frame, intr, order, VisionConfig()))

    def features_control() -> None:
        f = goal.features.evaluate(obs.moments, obs.plane)
        servo(f.error(goal.s_star), f.L, goal.L_star, exp.law)

    res[f"{key}_features_control_ms"] = stage_ms(features_control)
    if hasattr(backend, "close"):
        backend.close()
    return res


def first_run_rates(scenario: str, repeats: int) -> dict[str, float]:
    """``cold_first_run_s`` and ``warm_run_s``: ``legvs run SCENARIO`` as a new user's first
    command (an empty kernel cache: ``XDG_CACHE_HOME`` a fresh folder) and right after it
    (the same cache, now warm), side by side, medians of ``repeats`` pairs; whole processes."""
    import os
    import subprocess
    import sys
    import tempfile

    cold, warm = [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
            env = {**os.environ, "XDG_CACHE_HOME": cache}
            env.pop("NUMBA_CACHE_DIR", None)
            env.pop("LEGVS_JIT", None)
            cmd = [sys.executable, "-m", "legvs", "run", scenario, "--set", "output.plots=false"]
            for times, folder in ((cold, "cold"), (warm, "warm")):
                t = time.perf_counter()
                subprocess.run([*cmd, "--out", f"{out}/{folder}"], env=env, check=False,
                               capture_output=True)  # fmt: skip
                times.append(time.perf_counter() - t)
    name = Path(scenario).stem
    return {
        f"cold_first_run_{name}_s": statistics.median(cold),
        f"warm_run_{name}_s": statistics.median(warm),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--iterations", type=int, default=400)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--batched-workers", type=int, default=2)
    ap.add_argument("--batched-runs", type=int, default=500, help="runs per batched worker")
    ap.add_argument("--skip-mujoco", action="store_true", help="only the free-flying loop")
    ap.add_argument("--only-scenes", action="store_true", help="only the textured-scene loops")
    ap.add_argument(
        "--first-run",
        nargs="*",
        metavar="SCENARIO",
        help="also time legvs run SCENARIO cold (fresh kernel cache) against warm, side by "
        "side (default with no value: scenarios/er2.yaml, sim_quad.yaml, region.yaml)",
    )
    args = ap.parse_args()
    set_jit("eager")  # the speed of the compiled loops (the cold first run has its own pair)
    res: dict[str, float] = {}
    if args.only_scenes:
        res.update(scene_rates(150, args.repeats))
        for k, v in res.items():
            unit = "it/s" if k.endswith("_per_s") else k.rsplit("_", 1)[1]
            print(f"{k}: {v:,.2f} {unit} (median)")
        return
    for name in ("legendre", "geometric"):
        kinematic_rate(name, 20)  # warm caches
        rates = [kinematic_rate(name, args.iterations) for _ in range(args.repeats)]
        key = "kinematic_it_per_s" if name == "legendre" else f"kinematic_{name}_it_per_s"
        res[key] = statistics.median(rates)
    res.update(kinematic_stages("legendre"))
    res.update(photo_rate(150, args.repeats))
    for name in ("legendre", "geometric"):
        _batch_worker(name, 2, 10)  # compile or load the kernels once
        parts: list[dict[str, float]] = [{} for _ in range(args.repeats)]
        rates = [batched_rate(name, args.batched_workers, args.batched_runs, 600, p) for p in parts]
        key = "batched_it_per_s" if name == "legendre" else f"batched_{name}_it_per_s"
        res[key] = statistics.median(rates)
        if name == "legendre":  # where the wall clock went (medians over the repeats)
            res.update({k: statistics.median(p[k] for p in parts) for k in parts[0]})
    res["batched_cpu_us"] = batched_cpu_us("legendre")
    if not args.skip_mujoco:
        for w, h in ((640, 480), (320, 240)):
            res.update(mujoco_rate(w, h, 150, args.repeats))
        res.update(mujoco_region_rate(150, args.repeats))
    res.update(scene_rates(150, args.repeats) if not args.skip_mujoco else {})
    if args.first_run is not None:
        root = Path(__file__).resolve().parents[1] / "scenarios"
        names = args.first_run or [
            str(root / f) for f in ("er2.yaml", "sim_quad.yaml", "region.yaml")
        ]
        for scenario in names:
            res.update(first_run_rates(scenario, max(1, args.repeats // 2)))
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            unit = "it/s" if k.endswith("_per_s") else k.rsplit("_", 1)[1]
            print(f"{k}: {v:,.2f} {unit} (median)")


if __name__ == "__main__":
    main()

"""The ``legvs`` command line.

* ``legvs run FILE``: run a scenario, print a summary, write ``summary.json``, the time
  series, the resolved scenario and plots (and videos) into the output directory.
* ``legvs compare FILE``: the same scenario with several feature sets, overlaid.
* ``legvs validate FILE...``: check scenarios (schema, reachability) without running them.
* ``legvs features --json``: feature sets on JSON requests (``docs/features-cli.md``).

Exit status: 0 converged (or valid), 1 ran but did not converge, 2 invalid input. User
errors print one line on stderr, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from legvs import experiment, scenario
from legvs.errors import LegvsError
from legvs.features.evaluate import SingularInteractionWarning, evaluate_pair
from legvs.features.registry import FEATURE_SETS, make_feature_set, parse_feature_spec
from legvs.plots import plot_comparison
from legvs.runner import Trajectory
from legvs.scenario import Scenario
from legvs.sim.mujoco import EyeInHand

REQUEST_KINDS = ("points", "polygon")


class RequestError(LegvsError):
    """A malformed ``legvs features`` request."""


def _points(obj: object, field: str, n_min: int) -> np.ndarray:
    try:
        a = np.asarray(obj, dtype=float)
    except (TypeError, ValueError):
        raise RequestError(f"{field}: expected a list of [x, y] pairs, got {obj!r}") from None
    if a.ndim != 2 or a.shape[1] != 2 or len(a) < n_min or not np.all(np.isfinite(a)):
        raise RequestError(
            f"{field}: expected at least {n_min} finite [x, y] pairs, got {json.dumps(obj)[:80]}"
        )
    return a


def _plane(obj: object, field: str) -> np.ndarray:
    try:
        a = np.asarray(obj, dtype=float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise RequestError(f"{field}: expected [A, B, C] (3 finite numbers), got {obj!r}")
    return a


def evaluate_request(req: object) -> dict[str, object]:
    """Evaluate one request object (see the module docstring) into a response dict."""
    if not isinstance(req, dict):
        raise RequestError(f"request: expected a JSON object, got {type(req).__name__}")
    allowed = {"set", "kind", "points", "plane", "desired", "options"}
    unknown = sorted(set(req) - allowed)
    if unknown:
        raise RequestError(f"{unknown[0]}: unknown field, expected one of {sorted(allowed)}")
    name = req.get("set")
    if name not in FEATURE_SETS:
        raise RequestError(f"set: expected one of {sorted(FEATURE_SETS)}, got {name!r}")
    kind = req.get("kind", "points")
    if kind not in REQUEST_KINDS:
        raise RequestError(f"kind: expected one of {list(REQUEST_KINDS)}, got {kind!r}")
    n_min = 3 if kind == "polygon" else 1
    if "points" not in req:
        raise RequestError("points: missing (expected a list of [x, y] pairs)")
    xy = _points(req["points"], "points", n_min)
    plane = _plane(req.get("plane"), "plane")
    desired = req.get("desired")
    if not isinstance(desired, dict):
        raise RequestError(f"desired: expected an object with points, plane, z, got {desired!r}")
    bad = sorted(set(desired) - {"points", "plane", "z"})
    if bad:
        raise RequestError(f"desired.{bad[0]}: unknown field, expected points, plane, z")
    xy_star = _points(desired.get("points"), "desired.points", n_min)
    plane_star = _plane(desired.get("plane"), "desired.plane")
    z = desired.get("z")
    if not (isinstance(z, int | float) and not isinstance(z, bool) and z > 0 and math.isfinite(z)):
        raise RequestError(f"desired.z: expected a positive depth [m], got {z!r}")
    options = req.get("options", {})
    if not isinstance(options, dict):
        raise RequestError(f"options: expected an object, got {options!r}")
    try:
        fs = make_feature_set(name, options)
    except LegvsError as exc:
        raise RequestError(str(exc)) from None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularInteractionWarning)
        try:
            ev = evaluate_pair(fs, kind, xy, plane, xy_star, plane_star, float(z))
        except LegvsError as exc:
            raise RequestError(f"points: {exc}") from None
    return {
        "names": list(ev.current.names),
        "s": ev.current.s.tolist(),
        "s_star": ev.desired.s.tolist(),
        "error": ev.error.tolist(),
        "L": ev.current.L.tolist(),
        "L_star": ev.desired.L.tolist(),
        "warnings": list(ev.warnings),
    }


def cmd_features(args: argparse.Namespace) -> int:
    """``legvs features --json``: requests on stdin, responses on stdout."""
    text = sys.stdin.read()
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        print(f"legvs features: stdin: invalid JSON ({exc})", file=sys.stderr)
        return 2
    try:
        if isinstance(data, list):
            out: object = []
            for i, req in enumerate(data):
                try:
                    out.append(evaluate_request(req))  # type: ignore[union-attr]
                except RequestError as exc:
                    raise RequestError(f"request[{i}].{exc}") from None
        else:
            out = evaluate_request(data)
    except RequestError as exc:
        print(f"legvs features: {exc}", file=sys.stderr)
        return 2
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")
    return 0


def _load(
    path: str,
    overrides: Sequence[str],
    features: str | None = None,
    backend: str | None = None,
    out: str | None = None,
) -> Scenario:
    extra = list(overrides)
    if features:
        name, options = parse_feature_spec(features)
        extra.append(f"features.set={name}")
        if options:
            extra.append(f"features.options={json.dumps(options)}")
    if backend:
        extra.append(f"backend={backend}")
    if out:
        extra.append(f"output.directory={out}")
    return scenario.load(path, extra)


class Progress:
    """A one-line progress bar on a terminal (silent when stderr is not a TTY)."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.enabled = sys.stderr.isatty()
        self.last = 0.0

    def __call__(self, k: int, total: int, _: float) -> None:
        now = time.monotonic()
        if not self.enabled or now - self.last < 0.1:
            return
        self.last = now
        n = int(30 * (k + 1) / total)
        sys.stderr.write(f"\r{self.label} [{'#' * n}{'.' * (30 - n)}] {k + 1}/{total}")
        sys.stderr.flush()

    def done(self) -> None:
        if self.enabled:
            sys.stderr.write("\r" + " " * (len(self.label) + 50) + "\r")


def _print_summary(summary: dict[str, object], directory: Path) -> None:
    def fmt(v: object, unit: str = "", scale: float = 1.0, digits: str = ".3g") -> str:
        return "n/a" if v is None else f"{float(v) * scale:{digits}}{unit}"  # type: ignore[arg-type]

    print(f"scenario   {summary['scenario']} ({summary['backend']}, {summary['features']})")
    print(f"status     {summary['status']}: {summary['message']}")
    print(
        f"iterations {summary['iterations']}   simulated {fmt(summary['sim_time_s'], ' s')}"
        f"   wall {fmt(summary['wall_time_s'], ' s')}"
    )
    print(
        f"final      |s - s*| = {fmt(summary['final_feature_error'])}   "
        f"translation {fmt(summary['final_translation_error_m'], ' mm', 1e3)}   "
        f"rotation {fmt(summary['final_rotation_error_deg'], ' deg')}"
    )
    print(
        f"cond(L^)   {fmt(summary['min_condition_number'])} .. "
        f"{fmt(summary['max_condition_number'])}"
    )
    print(f"written    {directory}/")


def _run_one(
    sc: Scenario,
    source: str,
    directory: Path,
    video: bool,
    sinks: Sequence[Callable[[EyeInHand], experiment.FrameSink]] = (),
) -> experiment.RunResult:
    prep = experiment.prepare(sc, source)
    bar = Progress(f"{sc.name}/{sc.features.set}")
    try:
        return experiment.execute(prep, directory, bar, video, sinks)
    finally:
        bar.done()


def cmd_run(args: argparse.Namespace) -> int:
    """``legvs run FILE``."""
    sc = _load(args.file, args.set, args.features, args.backend, args.out)
    sinks = [_viewer(sc, args.argv)] if args.view else []
    directory = experiment.default_directory(sc)
    res = _run_one(sc, args.file, directory, args.video or sc.output.video, sinks)
    _print_summary(res.summary, directory)
    return 0 if res.summary["converged"] else 1


def _viewer(sc: Scenario, argv: Sequence[str]) -> Callable[[EyeInHand], experiment.FrameSink]:
    """The frame sink of ``--view``: MuJoCo's passive viewer on the arm.

    Restarts the process with ``MUJOCO_GL=glfw`` when needed (``argv`` are its arguments).
    """
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise LegvsError(
            "run --view: no display available (DISPLAY is not set); run without "
            "--view to record plots and videos instead"
        )
    if sc.backend != "mujoco":
        raise LegvsError("run --view: expected backend mujoco, got kinematic")
    if os.environ.get("MUJOCO_GL") != "glfw":
        # The viewer's window is a GLFW (GLX) context; an EGL off-screen context in the same
        # process makes its buffer swaps fail (GLXBadDrawable, measured under Xvfb). MuJoCo's
        # backend is fixed at its first import, so restart with GLFW for both.
        env = dict(os.environ, MUJOCO_GL="glfw")
        os.execve(sys.executable, [sys.executable, "-m", "legvs.cli", *argv], env)
    import mujoco
    import mujoco.viewer

    class Viewer:  # an experiment.FrameSink: the viewer shows the simulated arm live
        def __init__(self, sim: EyeInHand) -> None:
            model = sim.scene.model
            before = set(threading.enumerate())
            self.handle = mujoco.viewer.launch_passive(
                model, sim.data, show_left_ui=False, show_right_ui=False
            )
            # The handle does not expose the viewer's thread; keep it to join at close.
            self.threads = [t for t in threading.enumerate() if t not in before]
            self.handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self.handle.cam.fixedcamid = model.camera("overview").id

        def add(self, k: int, obs: object) -> None:
            self.handle.sync()

        def close(self) -> None:
            if sys.stdin.isatty() and self.handle.is_running():
                if sys.stderr.isatty():
                    sys.stderr.write("\n")  # below the progress bar, which is still drawn
                print("legvs run --view: run ended; close the viewer window to exit")
                try:
                    while self.handle.is_running():
                        time.sleep(0.05)
                except KeyboardInterrupt:
                    pass
            self.handle.close()
            # Join the viewer thread: it still destroys its window after is_running() turns
            # False, and GLFW's atexit teardown segfaults if it runs meanwhile (measured: 2
            # exits in 6 crashed when waiting on is_running() only).
            for thread in self.threads:
                thread.join(timeout=10.0)

    return Viewer


def cmd_compare(args: argparse.Namespace) -> int:
    """``legvs compare FILE``."""
    names = [n.strip() for n in args.features.split(",") if n.strip()]
    base = _load(args.file, args.set)
    root = (
        Path(args.out)
        if args.out
        else Path("runs") / f"{base.name}-compare-{time.strftime('%Y%m%d-%H%M%S')}"
    )
    runs: dict[str, Trajectory] = {}
    rows = []
    for name in names:
        sc = _load(args.file, args.set, features=name)
        res = _run_one(sc, args.file, root / name, False)
        runs[name] = res.trajectory
        rows.append(res.summary)
    plot_comparison(runs, root / "comparison", f"{base.name}: " + " vs ".join(names))
    (root / "comparison.json").write_text(json.dumps(rows, indent=2) + "\n")
    (root / "comparison.md").write_text(comparison_table(rows))
    print(comparison_table(rows))
    print(f"written    {root}/")
    return 0 if all(r["converged"] for r in rows) else 1


def comparison_table(rows: list[dict[str, object]]) -> str:
    """Markdown table of run summaries, one row per feature set."""

    def f(v: object, scale: float = 1.0) -> str:
        return "n/a" if v is None else f"{float(v) * scale:.3g}"  # type: ignore[arg-type]

    out = [
        "| features | status | iterations | sim time [s] | final |e| | translation [mm] "
        "| rotation [deg] | cond(L^) min..max |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['features']} | {r['status']} | {r['iterations']} | "
            f"{f(r['sim_time_s'])} | {f(r['final_feature_error'])} | "
            f"{f(r['final_translation_error_m'], 1e3)} | {f(r['final_rotation_error_deg'])} | "
            f"{f(r['min_condition_number'])}..{f(r['max_condition_number'])} |"
        )
    return "\n".join(out) + "\n"


def cmd_sweep(args: argparse.Namespace) -> int:
    """``legvs sweep FILE --runs N``."""
    from legvs import sweep

    sc = _load(args.file, args.set)
    experiment.prepare(sc, args.file)  # reject a bad scenario before any worker starts
    names = [n.strip() for n in args.features.split(",") if n.strip()]
    for n in names:
        parse_feature_spec(n)
    try:
        noises = [float(x) for x in args.noise.split(",")]
    except ValueError:
        raise LegvsError(f"--noise: expected comma-separated numbers, got {args.noise!r}") from None
    out = Path(args.out) if args.out else Path("runs") / f"{sc.name}-sweep-{args.seed}"
    bar = Progress(f"sweep {sc.name}")
    try:
        rows = sweep.run_sweep(
            sc,
            out,
            args.runs,
            names,
            noises,
            args.seed,
            args.workers,
            args.executor,
            args.scheduler,
            lambda k, n: bar(k - 1, max(n, 1), 0.0),
        )
    except KeyboardInterrupt:
        bar.done()
        print(
            f"legvs sweep: interrupted; the finished rows are in {out}/sweep.csv; run the "
            "same command again to resume",
            file=sys.stderr,
        )
        return 1
    bar.done()
    print(sweep.summary_markdown(sweep.summarize(rows)))
    print(f"written    {out}/ (sweep.csv, summary.md, summary.json)")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    """``legvs validate FILE...``: exit 0 when every file is valid, else 2."""
    status = 0
    for path in args.files:
        try:
            sc = scenario.load(path)
            experiment.prepare(sc, path)
            print(f"{path}: ok ({sc.backend}, {sc.features.set})")
        except LegvsError as exc:
            print(f"legvs: {exc}", file=sys.stderr)
            status = 2
    return status


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="legvs",
        description="Image-moment visual servoing with Legendre and geometric moments.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "features",
        help="evaluate feature sets (s, s*, L, L*) on JSON requests",
        description="Read one JSON request object (or an array of them) on stdin and print "
        "the response(s) on stdout. Request: {set, kind, points, plane, desired: {points, "
        "plane, z}, options}. See docs/features-cli.md.",
    )
    p.add_argument(
        "--json", action="store_true", required=True, help="JSON in, JSON out (the only format)"
    )
    p.set_defaults(func=cmd_features)

    overrides = dict(
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override a scenario value (YAML syntax), e.g. control.gain=0.3",
    )
    p = sub.add_parser(
        "run",
        help="run a scenario and record it",
        description="Run a scenario headless; print a summary; write "
        "summary.json, trajectory.npz/.csv, scenario.yaml, plots (and videos) "
        "into the output directory (default runs/<scenario>-<features>-<time>/). "
        "Exit 0 converged, 1 not converged, 2 invalid input.",
    )
    p.add_argument("file", help="scenario YAML file (docs/scenarios.md)")
    p.add_argument(
        "--features",
        help=f"feature set, one of {sorted(FEATURE_SETS)}, optionally with options: "
        "NAME:key=value[:key=value] (e.g. geometric:invariants=pxpy)",
    )
    p.add_argument("--backend", help="kinematic or mujoco")
    p.add_argument("--out", help="output directory")
    p.add_argument("--set", **overrides)
    p.add_argument("--video", action="store_true", help="write camera.mp4 and arm.mp4 (mujoco)")
    p.add_argument("--view", action="store_true", help="open MuJoCo's interactive viewer")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "compare",
        help="run a scenario with several feature sets, overlaid",
        description="Run the same scenario (same noise seed) with each feature "
        "set; write comparison.png/.pdf, comparison.md and comparison.json.",
    )
    p.add_argument("file")
    p.add_argument(
        "--features",
        default="legendre,geometric",
        help="comma-separated sets (default legendre,geometric)",
    )
    p.add_argument("--out", help="output directory")
    p.add_argument("--set", **overrides)
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser(
        "sweep",
        help="many random starts x feature sets x noise levels",
        description="Run the scenario from --runs random starts (within its sweep ranges) for "
        "each feature set and noise level, in parallel; write sweep.csv (one row a run), "
        "summary.md and summary.json. Rerunning the same command resumes an interrupted sweep.",
    )
    p.add_argument("file")
    p.add_argument("--runs", type=int, required=True, help="random starts")
    p.add_argument("--features", default="legendre,geometric", help="comma-separated sets")
    p.add_argument("--noise", default="0", help="comma-separated pixel sigmas, e.g. 0,0.5,1")
    p.add_argument("--seed", type=int, default=0, help="base seed (run i: SeedSequence([S, i]))")
    p.add_argument("--workers", type=int, default=2, help="parallel workers")
    p.add_argument("--executor", default="processes", choices=["processes", "dask"])
    p.add_argument("--scheduler", help="Dask scheduler address (default: a LocalCluster)")
    p.add_argument("--out", help="output directory (default runs/<scenario>-sweep-<seed>)")
    p.add_argument("--set", **overrides)
    p.set_defaults(func=cmd_sweep)

    from legvs.basin import add_parser as add_basin

    add_basin(sub)

    p = sub.add_parser(
        "validate",
        help="check scenario files without running them",
        description="Parse and check each file (schema, ranges, reachability "
        "of the desired and start poses). Exit 0 if all are valid, else 2.",
    )
    p.add_argument("files", nargs="+")
    p.set_defaults(func=cmd_validate)
    return parser


def _first_use_note() -> None:
    """Say why the very first run pauses (the kernels compile once, then load from disk)."""
    import numba

    folder = numba.config.CACHE_DIR
    if os.environ.get("NUMBA_CACHE_DIR") or not folder:
        return
    if not any(Path(folder).rglob("*.nbi")):  # no kernel index written yet
        print(
            f"legvs: first use: compiling the numeric kernels (about 15 s, once; cached in "
            f"{folder})",
            file=sys.stderr,
        )


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    if args.func in (cmd_run, cmd_compare, cmd_sweep):
        _first_use_note()
    try:
        return int(args.func(args))
    except LegvsError as exc:
        print(f"legvs: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

"""The ``swarm-mj`` command."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

from swarm_mj.config import ConfigError
from swarm_mj.fidelity import LEVELS
from swarm_mj.outlock import OutputBusy
from swarm_mj.registry import PluginError, load_plugins

EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--video-size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if not (16 <= w <= 3840 and 16 <= h <= 2160) or w % 2 or h % 2:
        raise argparse.ArgumentTypeError(f"--video-size {text!r}: width and height must be even, 16..3840 x 16..2160")
    return w, h


def _window(text: str) -> tuple[float, float]:
    try:
        start, end = (float(v) if v else None for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--video-window {text!r}: expected START:END in seconds, e.g. 60:120"
        ) from None
    start = 0.0 if start is None else start
    end = float("inf") if end is None else end
    if not 0 <= start < end:
        raise argparse.ArgumentTypeError(f"--video-window {text!r}: need 0 <= START < END")
    return start, end


def _seeds(text: str) -> list[int]:
    """``4-6`` or ``3,7,11``: the seeds of a sweep (``load_sweep`` checks them)."""
    first, dash, last = text.partition("-")
    try:
        return list(range(int(first), int(last) + 1)) if dash else [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seeds {text!r}: expected A-B (e.g. 4-6) or A,B,... (e.g. 3,7)") from None


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text} must be > 0")
    return value


def _plugin_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--plugin",
        dest="plugins",
        action="append",
        default=[],
        metavar="MODULE_OR_FILE",
        help="load controllers and scenarios from a module or a .py file (its CONTROLLERS and SCENARIOS "
        "dicts; repeatable)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="swarm-mj", description="MuJoCo simulator for swarm robotics.")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (_run_parser, _sweep_parser, _bench_parser, _list_parser, _report_parser, _view_parser, _plan_parser):
        add(sub)
    return parser


def _run_parser(sub) -> None:
    run = sub.add_parser("run", help="run one scenario file and write its outputs to a folder")
    run.add_argument("scenario", type=Path, help="scenario TOML file")
    run.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    run.add_argument("--seed", type=int, help="override run.seed")
    run.add_argument("--duration", type=_positive, help="override run.duration, simulated seconds")
    run.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override any key, e.g. --set swarm.0.count=4 (repeatable)",
    )
    run.add_argument("--record", action="store_true", help="write recording.rrd for the Rerun viewer")
    run.add_argument("--record-senses", action="store_true", help="also record every robot's sensor readings")
    run.add_argument(
        "--record-flush", type=_positive, default=10.0, metavar="S", help="write the recording to disk every S wall s"
    )
    run.add_argument("--video", action="store_true", help="write video.mp4 (headless)")
    run.add_argument(
        "--video-fps",
        type=_positive,
        default=5.0,
        help="frames per simulated second (played at 30 fps: below 30 is a time-lapse)",
    )
    run.add_argument("--video-size", type=_size, default=(640, 480), metavar="WxH")
    run.add_argument("--video-window", type=_window, metavar="START:END", help="simulated seconds to film")
    run.add_argument("--video-follow", metavar="ROBOT", help="follow this robot (e.g. footbot_003)")
    run.add_argument(
        "--video-ortho",
        action="store_true",
        help="an orthographic overhead camera: the whole floor, walls seen from straight above (long arenas)",
    )
    run.add_argument("--force", action="store_true", help="replace a non-empty output folder")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    _plugin_option(run)


def _sweep_parser(sub) -> None:
    sweep = sub.add_parser("sweep", help="run a sweep of seeded runs on Dask, resumable")
    sweep.add_argument("sweep", type=Path, help="sweep TOML file")
    sweep.add_argument("--out", type=Path, required=True, help="results folder")
    sweep.add_argument("--workers", type=int, help="local worker processes (default: the cores)")
    for flag, what in (("--tls-ca-file", "CA certificate(s)"), ("--tls-cert", "client certificate"),
                       ("--tls-key", "client private key")):  # fmt: skip
        sweep.add_argument(flag, type=Path, metavar="PEM", help=f"{what} for a tls:// scheduler (PEM file)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="use an existing Dask cluster, e.g. tcp://host:8786")
    sweep.add_argument("--resume", action="store_true", help="run only what is missing in --out")
    seeds = sweep.add_mutually_exclusive_group()
    seeds.add_argument("--repetitions", type=int, help="replace the file's repetitions (seeds 1..R)")
    seeds.add_argument(
        "--seeds",
        type=_seeds,
        metavar="A-B|A,B,...",
        help="run these seeds instead, e.g. 4-6 to add seeds to a sweep in a second --out folder",
    )
    sweep.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=[V,...]",
        help="replace one grid entry, e.g. --grid 'swarm.0.params.m=[0, 8]' (repeatable)",
    )
    sweep.add_argument(
        "--case",
        action="append",
        default=[],
        metavar="NAME",
        help="run only the [[cases]] of this name (repeatable): a reduced design",
    )
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    _plugin_option(sweep)


def _bench_parser(sub) -> None:
    bench = sub.add_parser("bench", help="real-time factors and cost breakdown of the benchmark cases")
    bench.add_argument("--quick", action="store_true", help="shorter timed stretches")
    bench.add_argument("--json", type=Path, help="also write the results as JSON")
    bench.add_argument(
        "--case",
        action="append",
        dest="cases",
        metavar="NAME",
        help="run only this case (repeatable): brutschy-18, pini-20, pini-20-2h, scale-18 ... scale-1000, env",
    )
    bench.add_argument("--fidelity", choices=list(LEVELS), action="append", help="only this fidelity level")
    _plugin_option(bench)


def _list_parser(sub) -> None:
    listing = sub.add_parser("list", help="what scenario files can name: controllers, scenarios, presets, robots")
    listing.add_argument("kind", nargs="?", choices=["controllers", "scenarios", "presets", "robots"])
    listing.add_argument("--json", action="store_true", help="one JSON object: kind -> entries")
    _plugin_option(listing)


def _report_parser(sub) -> None:
    report = sub.add_parser("report", help="write a study's reproduction report from sweep outputs")
    report.add_argument("study", type=Path, help="the study's folder, e.g. runs/brutschy2012")
    report.add_argument(
        "--from",
        dest="outputs",
        type=Path,
        nargs="+",
        default=[],
        help="sweep output folders to add to the study's result tables (none: regenerate from the committed tables)",
    )
    report.add_argument(
        "--figures", type=Path, help="where the PNG figures go (default: FIRST_OUTPUT/../figures, or ./figures)"
    )


def _view_parser(sub) -> None:
    view = sub.add_parser("view", help="open a recording in the Rerun viewer")
    view.add_argument("recording", type=Path)
    view.add_argument(
        "--web", action="store_true", help="serve Rerun's web viewer for the recording and print its URL (no display)"
    )
    view.add_argument("--web-port", type=int, default=9090, help="HTTP port of the web viewer (default 9090)")
    view.add_argument("--grpc-port", type=int, default=9876, help="gRPC port the recording is served on (default 9876)")


def _plan_parser(sub) -> None:
    plan = sub.add_parser("plan", help="robots per task and period for time-constrained tasks (Khaluf & Rammig)")
    plan.add_argument("tasks", type=Path, metavar="TASKS.toml", help="task file: swarm_size and [[task]] tables")
    plan.add_argument("--json", action="store_true", help="one JSON object: periods, n_opt, robots, matrices")
    plan.add_argument(
        "--monte-carlo",
        nargs="?",
        const="file",
        metavar="REPS",
        help="also check the plan by Monte-Carlo, REPS repetitions (default: the file's monte_carlo.repetitions)",
    )
    plan.add_argument("--seed", help="Monte-Carlo seed (default: the file's monte_carlo.seed)")
    plan.add_argument("--surplus", choices=["idle", "work"], help="robots beyond the plan: wait or draw a task too")
    plan.add_argument("--figure", type=Path, help="write the Monte-Carlo's accomplished parts vs sizes as PNG")


def _raise_interrupt(signum, frame):  # noqa: ARG001
    raise KeyboardInterrupt


def cmd_run(args: argparse.Namespace) -> int:
    from swarm_mj.config import load_config
    from swarm_mj.runner import OutputExists, RunFailed, RunOptions, run

    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"run.seed={args.seed}")
    if args.duration is not None:
        overrides.append(f"run.duration={args.duration}")
    opts = RunOptions(
        out=args.out,
        record=args.record or args.record_senses,
        record_senses=args.record_senses,
        record_flush=args.record_flush,
        video=args.video,
        video_fps=args.video_fps,
        video_size=args.video_size,
        video_window=args.video_window,
        video_follow=args.video_follow,
        video_ortho=args.video_ortho,
        force=args.force,
        quiet=args.quiet,
    )
    try:
        load_plugins(args.plugins)
        config = load_config(args.scenario, overrides)
        summary = run(config, opts)
    except (ConfigError, OutputExists, ValueError, KeyError, FileNotFoundError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"swarm-mj run: {message}", file=sys.stderr)
        return EXIT_USAGE
    except RunFailed as exc:
        print(f"swarm-mj run: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(f"swarm-mj run: interrupted; no output written to {args.out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if not args.quiet:
        print(
            f"{summary['sim_seconds']:.0f} simulated s in {summary['wall_seconds']:.1f} s "
            f"({summary['real_time_factor']:.1f}x real time); outputs in {args.out}"
        )
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from swarm_mj.sweep import load_sweep, run_sweep, start_worker_server, tls_security

    if args.workers is not None and args.workers < 1:
        print(f"swarm-mj sweep: --workers {args.workers} must be >= 1", file=sys.stderr)
        return EXIT_USAGE
    if args.scheduler is None:
        start_worker_server()  # the local workers' imports, beside this process's own work
    try:
        load_plugins(args.plugins)
        seeds = args.repetitions if args.seeds is None else args.seeds
        sweep = load_sweep(args.sweep, seeds, args.grid, args.plugins, args.case)
        security = tls_security(args.tls_ca_file, args.tls_cert, args.tls_key)
        table = run_sweep(sweep, args.out, args.workers, args.scheduler, args.resume, args.quiet, security)
    except (ConfigError, PluginError, OutputBusy) as exc:
        print(f"swarm-mj sweep: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(
            f"swarm-mj sweep: interrupted; finished runs are kept in {args.out} (continue with --resume)",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    failed = int((table.status != "ok").sum()) if len(table) else 0
    if not args.quiet:
        print(f"{len(table)} runs ({failed} failed); results in {args.out}/runs.parquet and {args.out}/summary.csv")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from swarm_mj.bench import HEADER, REPEATS, machine, run_bench, scaling_exponent, write_json

    try:
        load_plugins(args.plugins)
    except PluginError as exc:
        print(f"swarm-mj bench: {exc}", file=sys.stderr)
        return EXIT_USAGE
    info = machine()
    print(
        f"machine: {info['cpu']}, {info['cores']} cores, numpy's SIMD {info['simd']}, Python {info['python']}; "
        f"commit {info['commit']}; each case the fastest of {REPEATS} timed stretches (its floor's likewise)"
    )
    print(HEADER)
    try:
        results = run_bench(args.cases, args.quick, tuple(args.fidelity or LEVELS), plugins=args.plugins)
    except ValueError as exc:
        print(f"swarm-mj bench: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except RuntimeError as exc:
        print(f"swarm-mj bench: {exc}", file=sys.stderr)
        return 1
    for fidelity in LEVELS:
        p = scaling_exponent(results, fidelity)
        if p is not None:
            print(f"cost per physics step grows as N^{p:.2f} ({fidelity}, scale cases)")
    if args.json:
        write_json(results, args.json)
        print(f"wrote {args.json}")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from swarm_mj.catalog import KINDS, catalog, format_catalog

    try:
        load_plugins(args.plugins)
        found = catalog((args.kind,) if args.kind else KINDS)
    except PluginError as exc:
        print(f"swarm-mj list: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.json:
        print(json.dumps(found, indent=2, default=repr))
    else:
        print(format_catalog(found), end="")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from swarm_mj.reports import REPORTS

    name = args.study.resolve().name
    if name not in REPORTS:
        print(f"swarm-mj report: no report for study {name!r}; allowed: {', '.join(REPORTS)}", file=sys.stderr)
        return EXIT_USAGE
    for out in args.outputs:
        if not (out / "sweep.json").is_file() or not (out / "runs.parquet").is_file():
            print(
                f"swarm-mj report: {out} is not a finished sweep output (no sweep.json / runs.parquet)", file=sys.stderr
            )
            return EXIT_USAGE
    if not args.outputs and not (args.study / "results").is_dir():
        print(
            f"swarm-mj report: {args.study} has no results/ tables yet; run its sweeps, then "
            f"swarm-mj report {args.study} --from SWEEP_OUTPUT...",
            file=sys.stderr,
        )
        return EXIT_USAGE
    figures = args.figures or (args.outputs[0].resolve().parent / "figures" if args.outputs else Path("figures"))
    path = REPORTS[name](args.study, list(args.outputs), figures)
    print(f"wrote {path}; figures in {figures}")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """Open a recording in the desktop Rerun viewer, or with ``--web`` serve it to a browser (swarm_mj.viewer)."""
    path = args.recording
    if not path.is_file():
        print(f"swarm-mj view: {path} does not exist", file=sys.stderr)
        return EXIT_USAGE
    if not args.web:
        viewer = shutil.which("rerun")
        command = [viewer or "rerun", str(path)]
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or viewer is None:
            print("no display here; on a machine with a screen run:\n  " + " ".join(command))
            print(f"or serve it to a browser: swarm-mj view --web {path}")
            return 0
        return subprocess.call(command)

    from swarm_mj.viewer import port_error, serve_web

    error = port_error(args.web_port, args.grpc_port)
    if error is not None:
        print(error, file=sys.stderr)
        return EXIT_USAGE
    return serve_web(path, args.web_port, args.grpc_port)


def cmd_plan(args: argparse.Namespace) -> int:
    """Print a task file's allocation plan (swarm_mj.planner); --monte-carlo checks it (swarm_mj.plan_montecarlo)."""
    import json

    from swarm_mj.plan_file import PlanError, format_plan, load_plan_file, monte_carlo_settings
    from swarm_mj.plan_montecarlo import format_monte_carlo, simulate_plan, write_figure

    try:
        tasks = load_plan_file(args.tasks)
        settings = monte_carlo_settings(tasks, args.monte_carlo, args.seed, args.surplus, args.figure)
        plan = tasks.plan()
    except (PlanError, ValueError) as exc:
        print(f"swarm-mj plan: {exc}", file=sys.stderr)
        return EXIT_USAGE
    result = None if settings is None else simulate_plan(plan, settings.repetitions, settings.seed, settings.surplus)
    if result is not None and args.figure is not None:
        write_figure(result, args.figure, tasks.names)
    if args.json:
        print(json.dumps(plan.as_dict() | ({} if result is None else {"monte_carlo": result.as_dict()})))
        return 0
    print(format_plan(plan, tasks.names, f" ({args.tasks})"))
    if result is not None:
        print("\n" + format_monte_carlo(result, tasks.names))
    if args.figure is not None:
        print(f"wrote {args.figure}")
    return 0


def main(argv: list[str] | None = None) -> None:
    signal.signal(signal.SIGTERM, _raise_interrupt)
    args = build_parser().parse_args(argv)
    handler = {
        "run": cmd_run,
        "sweep": cmd_sweep,
        "bench": cmd_bench,
        "list": cmd_list,
        "report": cmd_report,
        "view": cmd_view,
        "plan": cmd_plan,
    }[args.command]
    sys.exit(handler(args))


if __name__ == "__main__":
    main()

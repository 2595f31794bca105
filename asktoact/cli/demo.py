"""``ask-to-act demo`` and ``ask-to-act run``: the episode runner in the loop, logged to Rerun.

- ``demo``: a small cached model (or ``--model``), a scripted set of episodes in the ``main``
  world that both acts and asks, one line printed per episode, ``recordings/demo.rrd``;
  ``--interactive`` reads commands and answers from the terminal.
- ``run``: headless scripted evaluation of grounded execution over a dataset split, with a
  progress bar, a summary, and optionally a recording and a JSONL file of episode records.
"""

from __future__ import annotations

import argparse
import atexit
import json
import signal
import time
from collections import Counter
from pathlib import Path

from asktoact.base import AskToActError

DEFAULT_DEMO_RECORDING = "recordings/demo.rrd"


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``demo`` and ``run``."""
    demo = sub.add_parser(
        "demo", help="scripted (or --interactive) episodes in the main world, logged to Rerun"
    )
    _common(demo)
    demo.add_argument("--record", default=DEFAULT_DEMO_RECORDING, help="recording file (.rrd)")
    demo.add_argument(
        "--interactive", action="store_true", help="read commands and answers from the terminal"
    )
    demo.add_argument(
        "--screenshot", metavar="PNG", help="save a headless-viewer picture of the recording"
    )
    demo.set_defaults(func=run_demo)

    run = sub.add_parser(
        "run", help="headless scripted evaluation of grounded execution, logged to Rerun"
    )
    _common(run)
    run.add_argument("--data", default="embedded", help="dataset folder, or 'embedded' (default)")
    run.add_argument("--split", default="test", choices=("train", "validation", "test"))
    run.add_argument("--episodes", type=int, default=20, help="episodes to run (first N rows)")
    run.add_argument("--record", default=None, help="recording file (.rrd); none by default")
    run.add_argument("--answers", default="oracle", choices=("oracle", "scripted"),
                     help="oracle: the gold label answers; scripted: the row's commander answer")  # fmt: skip
    run.add_argument("--out", default=None, help="write one JSON record per episode here (.jsonl)")
    run.set_defaults(func=run_eval)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model", default=None, help="model folder (default: the cached demo TF-IDF model)"
    )
    p.add_argument(
        "--policy",
        default=None,
        help="policy.json from `ask-to-act eval` (default: margin threshold)",
    )
    p.add_argument("--tau", type=float, default=None, help="ask threshold (overrides the policy's)")
    p.add_argument("--mechanism", choices=("prune", "rerun"), default=None)
    p.add_argument("--world", default="main")
    p.add_argument("--start", default=None, help="start place or room (default: the world's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--size", default="160x120", help="camera frame size WxH")
    p.add_argument("--spawn", action="store_true", help="stream to a native Rerun viewer")
    p.add_argument("--serve", action="store_true", help="serve the web viewer on 127.0.0.1")
    p.add_argument("--web-port", type=int, default=9090)
    p.add_argument("--grpc-port", type=int, default=9876)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise AskToActError(f"--size must look like 160x120, got {text!r}") from None
    return w, h


def _recorder(args, path: str | None, focus=None):
    from asktoact.recording.recorder import Recorder, RecordingConfig

    if path is None and not (args.spawn or args.serve):
        return None
    try:
        cfg = RecordingConfig(path=path, spawn=args.spawn, serve=args.serve,
                              grpc_port=args.grpc_port, focus=focus)  # fmt: skip
    except ValueError as exc:
        raise AskToActError(str(exc)) from None
    return Recorder(cfg)


def _setup(args, answers, record_path: str | None, log=print):
    """Model, agent, environment, recorder and runner from the parsed arguments."""
    from asktoact.episodes.demo import load_or_demo_model, make_agent
    from asktoact.episodes.runner import EpisodeRunner, RunnerConfig
    from asktoact.sim import SimConfig, make_env

    model = load_or_demo_model(args.model, log=log)
    try:
        agent = make_agent(args.policy, args.tau, args.mechanism)
        w, h = _size(args.size)
        env = make_env(args.world, config=SimConfig(width=w, height=h))
    except ValueError as exc:
        raise AskToActError(str(exc)) from None
    start = args.start or env.world.default_start
    env.reset(seed=args.seed, options={"start": start})
    recorder = _recorder(args, record_path, focus=(env.pose["x"] + 2.5, env.pose["y"] + 4.5))
    runner = EpisodeRunner(model, agent, env, answers, recorder, RunnerConfig(seed=args.seed))
    return runner, start


def _web(args, runner):
    """With --serve: the web viewer page (127.0.0.1) on the run's live gRPC stream."""
    if not args.serve or runner.recorder is None:
        return None
    from asktoact.recording.viewer import WebViewerServer

    server = WebViewerServer(runner.recorder.urls["grpc"], web_port=args.web_port).start()
    atexit.register(server.stop)  # never leave the viewer server behind
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    print(f"web viewer: {server.url}", flush=True)
    return server


def _exit_on_sigterm(signum, frame):
    raise SystemExit(128 + signum)


def _close(runner, web) -> None:
    if runner.recorder is not None:
        runner.recorder.close()
    if web is not None:
        web.stop()


def _finish(args, runner, path: str | None, web=None) -> None:
    if runner.recorder is None:
        return
    runner.recorder.close()
    if path:
        size = Path(path).stat().st_size
        print(f"recording: {path} ({size / 1024:.0f} KiB); view it with `rerun {path}`")
    if web is not None:
        print(f"serving {web.url} until Ctrl-C", flush=True)
        try:
            while web.process is not None and web.process.alive():
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            web.stop()
            print("stopped serving")


def _scripted(args) -> list:
    """The scripted episodes, from --start (or the main world's hallway, else the world's own
    default start)."""
    from dataclasses import replace

    from asktoact.episodes.demo import DEMO_EPISODES, DEMO_START

    start = args.start or (DEMO_START if args.world == "main" else None)
    return [replace(DEMO_EPISODES[0], start=start), *DEMO_EPISODES[1:]]


def run_demo(args) -> int:
    """``ask-to-act demo``."""
    from asktoact.episodes.demo import terminal_commands
    from asktoact.episodes.runner import KeyboardAnswers, ScriptedAnswers

    t0 = time.perf_counter()
    answers = KeyboardAnswers() if args.interactive else ScriptedAnswers()
    runner, _ = _setup(args, answers, args.record)
    web = _web(args, runner)
    specs = terminal_commands() if args.interactive else _scripted(args)
    try:
        results = runner.run_all(specs, on_result=lambda r: print(r.line(), flush=True))
    except KeyboardInterrupt:  # Ctrl-C mid-run: keep a complete file of what ran
        _close(runner, web)
        raise
    asked = sum(r.asked for r in results)
    print(f"{len(results)} episodes: {len(results) - asked} acted at once, {asked} asked first; "
          f"{time.perf_counter() - t0:.1f} s")  # fmt: skip
    _finish(args, runner, args.record, web)
    if args.screenshot and args.record:
        from asktoact.recording.recorder import TIMELINE_SIM
        from asktoact.recording.viewer import screenshot_recording

        asked = [r.index for r in results if r.asked] or [len(results) - 1]
        at = runner.recorder.spans[asked[-1]][1] if results else 0.0  # the last question asked
        shots = screenshot_recording(args.record, args.screenshot, timeline=TIMELINE_SIM, time_s=at)
        print("screenshots: " + ", ".join(str(p) for p in shots.values()))
    return 0


def run_eval(args) -> int:
    """``ask-to-act run``."""
    from tqdm import tqdm

    from asktoact.episodes.runner import OracleAnswers, ScriptedAnswers, specs_from_rows
    from asktoact.grounding.data import load_split

    if args.model is None:
        raise AskToActError("`run` needs --model DIR (train one with `ask-to-act train`)")
    if args.episodes < 1:
        raise AskToActError("--episodes must be at least 1")
    rows = load_split(args.data, args.split)[: args.episodes]
    answers = OracleAnswers() if args.answers == "oracle" else ScriptedAnswers()
    runner, start = _setup(args, answers, args.record, log=lambda m: tqdm.write(m))
    web = _web(args, runner)
    specs = specs_from_rows(rows, start=start)
    t0 = time.perf_counter()
    with tqdm(total=len(specs), desc="episodes", unit="ep") as bar:
        try:
            results = runner.run_all(specs, on_result=lambda r: bar.update(1))
        except KeyboardInterrupt:
            _close(runner, web)
            raise
    wall = time.perf_counter() - t0
    _print_summary(results, wall)
    if args.out:
        from asktoact.base import write_jsonl

        write_jsonl(args.out, (r.to_dict() for r in results))
        print(f"episodes: {args.out}")
    _finish(args, runner, args.record, web)
    return 0


def _print_summary(results, wall: float) -> None:
    n = len(results)
    scored = [r for r in results if r.correct is not None]
    acc = sum(r.correct for r in scored) / len(scored) if scored else float("nan")
    statuses = Counter(r.status for r in results)
    print(json.dumps({
        "episodes": n, "accuracy": round(acc, 4), "ask_rate": round(sum(r.asked for r in results) / n, 4),
        "status": dict(statuses), "wall_seconds": round(wall, 2),
        "seconds_per_episode": round(wall / n, 4),
    }))  # fmt: skip

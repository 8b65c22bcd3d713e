"""The lab in a browser, measured in headless Chromium side by side with Python on this machine.

- speed: the page's physics (MuJoCo's WebAssembly build, web/src/sim.js) walking the table's walk
  policy for N actions, in real-time multiples (sim seconds per wall second), and its ratio to
  native ``WalkerSim.go`` on the same body, policy and actions (taken in turns, medians);
- "skip 500": the page's skip (500 actions of Q-learning in physics, no drawing; target at most
  60 s);
- memory: the WASM heap (MuJoCo's linear memory) before and after 10,000 actions (target: grows
  at most 10%).

It drives web/index.html through its hook, window.mjwalkerLab, as tests/test_browser.py does:
Debian's chromium (no browser downloaded), Playwright for Python (pip install ".[browser]"),
web/node_modules (npm ci --prefix web), the page served by mjwalker.app.web.server on 127.0.0.1.
Prints each figure with its target and writes them all to --json (default: bench_web.json).
--quick is a smoke run: few actions, a skip of 50 (its 500 extrapolated, and said so), a heap
over 300 actions. --screenshot [PATH] saves the page (default docs/browser.png), taken in
headless Chromium after a walk and some Q-learning.

    python scripts/bench_web.py [--quick] [--body biped] [--screenshot [docs/browser.png]]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WEB = ROOT / "web"  # the checkout's page
SPEED_TARGET = 10.0  # x real time, at least
SKIP_TARGET = 60.0  # s, at most
HEAP_TARGET = 0.10  # growth over 10,000 actions, at most


def chromium() -> str:
    found = os.environ.get("MJWALKER_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(found).is_file():
        sys.exit("bench_web: no Chromium (apt-get install chromium); it downloads no browser")
    return found


def native_walk(body: str, actions: int) -> dict:
    """WalkerSim.go for `actions` actions of the table's walk policy from the walk start."""
    from mjwalker.lab.settings import WALK_START
    from mjwalker.physics import trials
    from mjwalker.physics.sim import WalkerSim

    sim = WalkerSim(body=body)
    policy = trials.table_walk_policy()
    state = sim.reset(WALK_START)
    started = time.perf_counter()
    for _ in range(actions):
        state, _ = sim.go(int(policy[state]))
    seconds = time.perf_counter() - started
    return {"seconds": seconds, "sim_seconds": actions * sim.action_time}


def line(name: str, value: str, target: str = "", ok: bool | None = None) -> None:
    verdict = "" if ok is None else ("  ok" if ok else "  MISSED")
    print(f"{name:<44} {value:<28} {target}{verdict}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run (few actions)")
    parser.add_argument("--body", default="biped", help="the body timed (default: biped)")
    parser.add_argument("--json", default="bench_web.json", help="where the figures go")
    parser.add_argument(
        "--screenshot",
        nargs="?",
        const=str(ROOT / "docs" / "browser.png"),
        default=None,
        help="save a screenshot of the page (default path: docs/browser.png)",
    )
    args = parser.parse_args(argv)
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sys.exit("bench_web: pip install '.[browser]' (Playwright for Python)")
    from mjwalker.app import web

    if not (WEB / "node_modules" / "@mujoco" / "mujoco" / "mujoco.js").is_file():
        sys.exit("bench_web: npm ci --prefix web")

    speed_actions, rounds = (20, 1) if args.quick else (200, 3)
    skip_actions = 50 if args.quick else 500
    heap_actions = 300 if args.quick else 10_000
    figures: dict = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}",
        "body": args.body,
        "quick": args.quick,
    }
    httpd = web.server(0, WEB)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    url = "http://{}:{}/index.html".format(*httpd.server_address[:2])
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=chromium(), args=web.CHROMIUM_ARGS)
            figures["chromium"] = browser.version
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            started = time.perf_counter()
            page.goto(url)
            page.wait_for_function("window.mjwalkerLab !== undefined")
            page.evaluate("window.mjwalkerLab.ready")
            figures["page load (s)"] = time.perf_counter() - started

            def call(name: str, *values):
                return page.evaluate(
                    "([name, values]) => window.mjwalkerLab[name](...values)",
                    [name, list(values)],
                )

            call("setBody", args.body)
            call("timeActions", 4)  # warm up both
            native_walk(args.body, 4)
            ours, theirs = [], []
            for _ in range(rounds):  # in turns
                ours.append(call("timeActions", speed_actions))
                theirs.append(native_walk(args.body, speed_actions))
            page_rt = statistics.median(r["simSeconds"] / r["seconds"] for r in ours)
            native_rt = statistics.median(r["sim_seconds"] / r["seconds"] for r in theirs)
            figures["page physics (x real time)"] = page_rt
            figures["native WalkerSim.go (x real time)"] = native_rt
            figures["page / native speed"] = page_rt / native_rt
            figures["speed actions"] = speed_actions
            line(
                f"page physics, {args.body}, {speed_actions} actions",
                f"{page_rt:.1f}x real time",
                f"target >= {SPEED_TARGET:.0f}x",
                page_rt >= SPEED_TARGET,
            )
            line("native WalkerSim.go, same actions", f"{native_rt:.1f}x real time")
            line("page / native", f"{page_rt / native_rt:.2f}")

            call("learn", 0, 0, "physics")
            seconds = call("skip", skip_actions)
            skip500 = seconds * 500 / skip_actions
            figures["skip actions timed"] = skip_actions
            figures["skip 500 (s)"] = skip500
            extrapolated = (
                "" if skip_actions == 500 else f" (from {skip_actions}: x{500 / skip_actions:.0f})"
            )
            line(
                "skip 500 (Q-learning in physics)",
                f"{skip500:.1f} s{extrapolated}",
                f"target <= {SKIP_TARGET:.0f} s",
                skip500 <= SKIP_TARGET,
            )

            call("timeActions", 100)  # the heap after a warm-up
            before = call("heapBytes")
            timed = call("timeActions", heap_actions)
            after = call("heapBytes")
            growth = after / before - 1
            figures["heap actions"] = heap_actions
            figures["heap before (bytes)"] = before
            figures["heap after (bytes)"] = after
            figures["heap growth"] = growth
            figures["heap run (s)"] = timed["seconds"]
            line(
                f"WASM heap over {heap_actions} actions",
                f"{before / 2**20:.1f} -> {after / 2**20:.1f} MiB ({100 * growth:+.1f}%)",
                f"target <= {100 * HEAP_TARGET:.0f}% over 10,000",
                growth <= HEAP_TARGET,
            )

            if args.screenshot:
                call("setBody", "biped")
                call("usePreset", "walk")
                call("policyIteration", None, 0.9)
                call("learn", 0, 40 if not args.quick else 8, "physics")
                call("walk", None, 9, 1)
                call("render")
                path = Path(args.screenshot)
                path.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(path))
                figures["screenshot"] = str(path)
                line("screenshot", str(path))
            browser.close()
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join()
    Path(args.json).write_text(json.dumps(figures, indent=1) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The lab in a real browser: web/index.html in headless Chromium (Debian's ``chromium``, driven by
Playwright without a downloaded browser), served by ``mjwalker.app.web.server`` on 127.0.0.1.

One browser and one page load serve the whole module (the ``lab`` fixture); every test drives
the page's own code through its hook, ``window.mjwalkerLab``, and compares with Python: the 64
pairs from rest and the table's walk (the physics, MuJoCo's WebAssembly against the Python
package's MuJoCo), policy iteration, seeded Q-learning's gait name, the drawing, and refused
input."""

from __future__ import annotations

import os
import shutil
import threading
from pathlib import Path

import numpy as np
import pytest

from mjwalker.app import web
from mjwalker.lab import gaits, solvers, table
from mjwalker.lab.settings import GAMMA, LAB_Q_SETTINGS, WALK_START

WEB = Path(__file__).resolve().parent.parent / "web"  # the checkout's page (tests run there)

pytestmark = pytest.mark.xdist_group("browser")

WALK_STEPS = 160
DX_TOLERANCE = 1e-9  # m


def chromium() -> str | None:
    """Debian's chromium (or $MJWALKER_CHROMIUM): the browser the page is tested in."""
    found = os.environ.get("MJWALKER_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    return found if Path(found).is_file() else None


def missing() -> str | None:
    """Why the browser tests cannot run here, or None."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed: pip install '.[browser]'"
    if chromium() is None:
        return "no Chromium: apt-get install chromium (the tests download no browser)"
    modules = WEB / "node_modules"
    if (
        not (modules / "@mujoco" / "mujoco" / "mujoco.js").is_file()
        or not (modules / "three" / "build" / "three.module.js").is_file()
    ):
        return "no web/node_modules: npm ci --prefix web"
    return None


def launch(playwright):
    """Headless Chromium with WebGL2 on SwiftShader (no GPU needed)."""
    return playwright.chromium.launch(executable_path=chromium(), args=web.CHROMIUM_ARGS)


class Served:
    """web/ served on 127.0.0.1 at a free port, in a thread, for as long as the block runs."""

    def __enter__(self) -> str:
        self.httpd = web.server(0, WEB)
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()
        host, port = self.httpd.server_address[:2]
        return f"http://{host}:{port}/index.html"

    def __exit__(self, *exc) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join()


def open_page(browser, url: str, errors: list[str]):
    """The page loaded and ready (MuJoCo and the lab loaded, the biped drawn)."""
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.goto(url)
    page.wait_for_function("window.mjwalkerLab !== undefined")
    assert page.evaluate("window.mjwalkerLab.ready") is True
    return page


@pytest.fixture(scope="module")
def lab():
    """The page, in one browser, loaded once for the module; and the errors it reported."""
    reason = missing()
    if reason:
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    errors: list[str] = []
    with Served() as url, sync_playwright() as playwright:
        browser = launch(playwright)
        try:
            page = open_page(browser, url, errors)
            yield page, errors
        finally:
            browser.close()


@pytest.fixture(scope="module")
def page(lab):
    return lab[0]


@pytest.fixture(scope="module")
def python_physics():
    """Python's answers: the biped's 64 pairs from rest and its table walk."""
    from mjwalker.physics import trials
    from mjwalker.physics.sim import WalkerSim

    walker = WalkerSim()
    rows = trials.check(walker)
    walk = trials.walk(walker, trials.table_walk_policy(), WALK_STEPS, WALK_START)
    return rows, walk


def call(page, name: str, *args):
    """window.mjwalkerLab[name](...args), awaited in the page."""
    return page.evaluate("([name, args]) => window.mjwalkerLab[name](...args)", [name, list(args)])


# -- the physics ----------------------------------------------------------------------------------


def test_the_page_loads_without_errors(lab):
    page, errors = lab
    assert "Ready" in page.locator("#message").inner_text()
    assert call(page, "body") == "biped"
    assert call(page, "bodies") == ["biped", "hexapod", "dm_walker"]
    assert errors == []


def test_every_pair_gives_pythons_next_state_fall_and_dx(page, python_physics):
    rows, _ = python_physics
    answer = call(page, "check", "biped")
    ours = answer["rows"]
    assert len(ours) == len(rows) == 64
    for js, py in zip(ours, rows, strict=True):
        assert (js["state"], js["action"]) == (py.state, py.action)
        assert js["next_state"] == py.next_state, (py.state, py.action)
        assert js["fell"] == py.fell, (py.state, py.action)
    difference = max(abs(js["dx"] - py.dx) for js, py in zip(ours, rows, strict=True))
    print(f"browser vs Python, 64 pairs: largest |dx difference| {difference:.3g} m")
    assert difference <= DX_TOLERANCE
    assert answer["agree"] == sum(py.next_state == py.expected for py in rows)
    assert answer["falls"] == sum(py.fell for py in rows)
    shown = page.locator("#check-out").inner_text()
    assert f"{answer['agree']}/64" in shown


def test_every_pair_gives_pythons_transition_on_the_hexapod(page):
    from mjwalker.physics import trials
    from mjwalker.physics.sim import WalkerSim

    rows = trials.check(WalkerSim(body="hexapod"))
    try:
        ours = call(page, "check", "hexapod")["rows"]
    finally:
        call(page, "setBody", "biped")
    for js, py in zip(ours, rows, strict=True):
        assert (js["next_state"], js["fell"]) == (py.next_state, py.fell), (py.state, py.action)
    difference = max(abs(js["dx"] - py.dx) for js, py in zip(ours, rows, strict=True))
    print(f"browser vs Python, the hexapod's 64 pairs: largest |dx difference| {difference:.3g} m")
    assert difference <= DX_TOLERANCE


def test_the_tables_walk_covers_pythons_distance(page, python_physics):
    _, walk = python_physics
    from mjwalker.physics import trials

    policy = [int(a) for a in trials.table_walk_policy()]
    ours = call(page, "walk", policy, WALK_STEPS, WALK_START)
    difference = abs(ours["distance"] - walk.distance)
    print(
        f"browser vs Python, {WALK_STEPS}-action walk: {ours['distance']!r} m vs "
        f"{walk.distance!r} m, difference {difference:.3g} m"
    )
    assert difference <= DX_TOLERANCE
    assert ours["states"] == [int(s) for s in walk.states]
    assert ours["falls"] == walk.falls


# -- the lab ---------------------------------------------------------------------------------------


def _rewards():
    rng = np.random.default_rng(2028)
    cases = [(matrix, gamma) for matrix in table.REWARDS.values() for gamma in (GAMMA, 0.5)]
    cases += [(rng.normal(size=(16, 4)), GAMMA), (rng.integers(-1, 2, size=(16, 4)) * 1.0, 0.8)]
    return cases


def test_policy_iteration_gives_the_identical_policy(page):
    for rew, gamma in _rewards():
        answer = call(page, "policyIteration", rew.tolist(), gamma)
        assert answer["ok"], answer
        expected = solvers.policy_iteration(table.TRANS, rew, gamma).policy
        assert answer["policy"] == expected.tolist()
        gait = solvers.gait_cycle(expected, table.TRANS, WALK_START)
        assert answer["name"] == gaits.gait_name(gait)
        assert answer["story"] == gaits.story(gait)
    # the walk preset's policy is the 8-step walk, drawn on the page's grid
    call(page, "usePreset", "walk")
    answer = call(page, "policyIteration", None, GAMMA)
    assert answer["name"] == "the 8-step walk"
    assert "the 8-step walk" in page.locator("#pi-gait").inner_text()
    assert page.locator("#pi-grid td.cycle").count() == 8


def test_seeded_q_learning_learns_a_gait_python_names(page):
    call(page, "usePreset", "walk")
    named = set(gaits.KNOWN_GAITS.values())
    for seed in (0, 1):
        learnt = call(page, "learn", seed, LAB_Q_SETTINGS.steps, "table")
        gait = solvers.gait_cycle(learnt["policy"], table.TRANS, WALK_START)
        assert gaits.gait_name(gait) in named
        assert learnt["name"] == gaits.gait_name(gait)
        assert learnt["story"] == gaits.story(gait)
        assert learnt["curve"] == LAB_Q_SETTINGS.steps
        assert learnt["name"] in page.locator("#learnt").inner_text()


def test_q_learning_runs_live_in_physics(page):
    learnt = call(page, "learn", 3, 12, "physics")
    assert learnt["t"] == 12 and learnt["curve"] == 12
    assert np.asarray(learnt["Q"]).shape == (16, 4)
    assert "after 12 actions" in page.locator("#learnt").inner_text().lower()
    stats = page.locator("#stats").inner_text()
    assert "energy" in stats
    # the buttons: learn live (flat out), pause; the animation loop takes the actions
    call(page, "setSpeed", 7)
    page.click("#learn")
    page.wait_for_function("window.mjwalkerLab.learnerSteps() >= 15", timeout=30_000)
    page.click("#pause")
    assert call(page, "paused") is True
    t = call(page, "learnerSteps")
    page.wait_for_timeout(300)
    assert call(page, "learnerSteps") == t  # paused: no action taken
    call(page, "stop")
    call(page, "setSpeed", 4)


# -- the drawing -----------------------------------------------------------------------------------


def test_two_screenshots_differ_and_show_the_robot(page):
    canvas = page.locator("#view")
    call(page, "walk", None, 1, WALK_START)
    call(page, "render")
    before = canvas.screenshot()
    seen = call(page, "pixels")
    call(page, "walk", None, 6, WALK_START)
    call(page, "render")
    after = canvas.screenshot()
    assert before[:8] == after[:8] == b"\x89PNG\r\n\x1a\n"
    assert before != after
    # the legs' red and blue cover a good part of the view (620x420 px here), among many colours
    assert seen["robot"] > 500, seen
    assert seen["colours"] > 20, seen
    assert call(page, "pixels")["robot"] > 500


# -- bad input -------------------------------------------------------------------------------------


def test_bad_input_is_refused_with_a_message_and_breaks_nothing(page):
    call(page, "usePreset", "walk")
    good = call(page, "rewards")
    text = "\n".join(" ".join(str(v) for v in row) for row in good)
    refused = call(page, "setRewardText", text.replace("-1", "NaN", 1))
    assert not refused["ok"] and "NaN" in refused["message"]
    message = page.locator("#message")
    assert "Refused" in message.inner_text() and "NaN" in message.inner_text()
    assert "error" in message.get_attribute("class")
    assert call(page, "rewards") == good  # the matrix as it was

    epsilon = call(page, "epsilon")
    refused = call(page, "setEpsilon", 1.5)
    assert not refused["ok"] and "epsilon" in refused["message"]
    assert "epsilon" in message.inner_text() and "1.5" in message.inner_text()
    assert call(page, "epsilon") == epsilon
    assert page.locator("#epsilon").input_value() == str(epsilon)

    # and the page still works: policy iteration, a walk, an accepted epsilon
    assert call(page, "policyIteration", None, GAMMA)["name"] == "the 8-step walk"
    assert call(page, "walk", None, 2, WALK_START)["steps"] == 2
    assert call(page, "setEpsilon", 0.2)["ok"]
    assert call(page, "epsilon") == 0.2

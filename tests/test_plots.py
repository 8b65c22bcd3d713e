import numpy as np
import pytest
from matplotlib.colors import to_rgba
from PIL import Image

from mjwalker.app import cli
from mjwalker.clients import plots
from mjwalker.core import figures
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import solvers, table


def gait_cells(figure):
    """The states whose cells are highlighted as on the gait, read from the drawn figure."""
    highlighted = set()
    for ax in figure.axes:
        if any(
            getattr(patch, "get_facecolor", None)
            and patch.get_facecolor() == to_rgba(plots.GAIT_COLOUR)
            for patch in ax.patches
        ):
            highlighted.add(int(ax.get_title().split()[1]))
    return highlighted


@pytest.mark.parametrize("preset", ["walk", "minimal"])
def test_policy_grid_draws_each_state_with_its_action_and_value_and_marks_the_gait(preset):
    rew = table.REWARDS[preset]
    policy, value = solvers.policy_iteration(table.TRANS, rew, 0.9)
    figure = plots.policy_grid(policy, value, rew=rew)
    titles = {int(ax.get_title().split()[1]): ax.get_title() for ax in figure.axes}
    assert sorted(titles) == list(range(16))
    for state, title in titles.items():
        action = int(policy[state])
        assert f"state {state} → {table.TRANS[state][action]}" in title
        assert f"a{action} {table.classify(state, action).value}" in title
        assert f"V {value[state]:.2f}" in title
    assert gait_cells(figure) == set(solvers.gait_cycle(policy, table.TRANS, 0).cycle)
    # the lab's layout: rows by the left leg's pose, columns by the right leg's
    ax = figure.axes[7]  # row 1, column 3
    assert ax.get_title().startswith("state 7 ")


def test_learning_draws_the_curve_and_the_q_table():
    result = solvers.q_learning(table.Environment(0), 2000, seed=1)
    curve = result.reward_rate(100)
    figure = plots.learning(result.Q, curve, optimal_rate=0.25)
    line = figure.axes[0].lines[0]
    assert np.array_equal(line.get_ydata(), curve)
    heatmap = figure.axes[1].images[0]
    assert np.array_equal(np.asarray(heatmap.get_array()), result.Q)
    framed = [patch.get_xy() for patch in figure.axes[1].patches]
    assert [(x + 0.5, y + 0.5) for x, y in framed] == [(a, s) for s, a in enumerate(result.policy)]


def test_solve_and_learn_write_pngs(tmp_path, capsys):
    grid, curve = tmp_path / "grid.png", tmp_path / "curve.png"
    assert cli.main(["solve", "--plot", str(grid)]) == 0
    assert cli.main(["learn", "--seed", "0", "--steps", "3000", "--plot", str(curve)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {grid}" in out and f"wrote {curve}" in out
    for path, size in ((grid, (800, 960)), (curve, (1120, 620))):
        image = np.asarray(Image.open(path).convert("RGB"))
        assert image.shape[:2] == size[::-1] and image.std() > 10
    gait = np.asarray(Image.open(grid).convert("RGB"))
    gold = np.array([int(plots.GAIT_COLOUR[i : i + 2], 16) for i in (1, 3, 5)])
    assert (np.abs(gait.astype(int) - gold).sum(axis=-1) < 6).mean() > 0.05


def test_a_plot_name_must_end_in_png(tmp_path, capsys):
    assert cli.main(["solve", "--plot", str(tmp_path / "grid.jpg")]) == 2
    assert capsys.readouterr().err.count("\n") == 1 and not list(tmp_path.iterdir())
    with pytest.raises(InvalidArgumentError):
        figures.save(plots.learning(np.zeros((16, 4))), tmp_path / "q.svg")


def test_learn_in_the_sim_plots_metres_per_step_against_the_table_gait(
    tmp_path, capsys, short_walks
):
    # The table's gait, walked one cycle, gives the metres per step; the curve still averages a
    # whole window (100 steps).
    curve = tmp_path / "sim.png"
    argv = ["learn", "--env", "sim", "--steps", "120", "--seed", "0", "--plot", str(curve)]
    assert cli.main(argv) == 0
    assert f"wrote {curve}" in capsys.readouterr().out
    assert np.asarray(Image.open(curve).convert("RGB")).shape == (620, 1120, 3)
    model = tmp_path / "model.png"  # model identification has no learning curve: the Q table alone
    assert cli.main(["learn", "--env", "sim", "--method", "model", "--plot", str(model)]) == 0
    assert np.asarray(Image.open(model).convert("RGB")).shape == (620, 600, 3)

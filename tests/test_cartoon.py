import numpy as np
import pytest

from mjwalker.lab import cartoon, table


def foot_cells(state):
    lines = cartoon.figure(state)
    return {
        ch: (row, col)
        for row, line in enumerate(lines)
        for col, ch in enumerate(line)
        if ch in "RL"
    }


@pytest.mark.parametrize("state", range(16))
def test_text_figure_puts_each_foot_where_its_pose_says(state):
    lines = cartoon.figure(state)
    assert len(lines) == 5 and len({len(line) for line in lines}) == 1
    feet = foot_cells(state)
    hip = lines[0].index("[") + 2
    for letter, pose in zip("RL", table.decode(state), strict=True):
        row, col = feet[letter]
        assert (col > hip) == pose.forward
        assert row == (2 if pose.up else 3)


def test_strip_captions_states_and_moves():
    text = cartoon.strip([7, 4], [1, 3])
    assert "s=7" in text and "s=4" in text and "a1 push" in text and "a3 swing" in text


def test_png_strip_is_an_image_with_one_panel_per_state(tmp_path):
    import matplotlib.image

    path = cartoon.save_strip([1, 2, 3, 7], tmp_path / "gait.png", [1, 0, 2, 1])
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[1] > 2 * image.shape[0]
    assert np.unique(image.reshape(-1, image.shape[2]), axis=0).shape[0] > 10

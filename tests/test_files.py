import json

import numpy as np
import pytest

from mjwalker.core import files
from mjwalker.core.errors import InvalidFileError
from mjwalker.lab import table


def test_reward_json_and_csv_round_trip(tmp_path):
    matrix = np.arange(64, dtype=float).reshape(16, 4) / 10
    (tmp_path / "r.json").write_text(json.dumps(matrix.tolist()))
    (tmp_path / "wrapped.json").write_text(json.dumps({"rew": matrix.tolist()}))
    (tmp_path / "r.csv").write_text(
        "# my rewards\n" + "\n".join(",".join(map(str, r)) for r in matrix)
    )
    for name in ("r.json", "wrapped.json", "r.csv"):
        np.testing.assert_array_equal(table.rewards(str(tmp_path / name)), matrix)


@pytest.mark.parametrize(
    ("header", "separator"),
    [("", ";"), ("", "\t"), ("", "  "), ("a0,a1,a2,a3\n", ","), ("s;a\n", ";")],
)
def test_reward_csv_with_a_header_or_other_separators_reads(tmp_path, header, separator):
    # once "line 1 of reward file is not all numbers: 1;0;0;-1" (issue 27)
    matrix = np.arange(64, dtype=float).reshape(16, 4) / 10 - 3
    path = tmp_path / "r.csv"
    path.write_text(header + "\n".join(separator.join(map(str, row)) for row in matrix))
    np.testing.assert_array_equal(table.rewards(str(path)), matrix)


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("comma-decimals.csv", "0,5;1;0;0\n" * 16, "separates with both ',' and ';': use one"),
        ("header-only.csv", "a;b;c;d\n", "line 1 .* not all numbers"),
        ("missing.json", None, "not found"),
        ("empty.json", "", "empty"),
        ("bad.json", "[[1, 2,", "malformed JSON"),
        ("shape.json", "[[1, 2, 3, 4]]", "shape 16x4, got 1x4"),
        ("ragged.json", json.dumps([[0] * 4] * 15 + [[0] * 3]), "16 rows of 4"),
        ("nan.json", json.dumps([[0] * 4] * 15 + [[0, 0, 0, "NaN"]]), "16 rows of 4"),
        (
            "nan-literal.json",
            "[" + ",".join(["[0, 0, 0, 0]"] * 15 + ["[0, NaN, 0, 0]"]) + "]",
            "NaN is not a finite number",
        ),
        ("bools.json", json.dumps([[True] * 4] * 16), "16 rows of 4 numbers"),
        (
            "inf.csv",
            "\n".join(["0,0,0,0"] * 15 + ["0,0,inf,0"]),
            "line 16 .*inf is not a finite number",
        ),
        ("words.csv", "a,b,c,d\n", "line 1 .* not all numbers"),
        ("r.txt", "0", "must end in .json or .csv"),
    ],
)
def test_malformed_reward_files(tmp_path, name, content, message):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    with pytest.raises(InvalidFileError, match=message):
        files.read_reward_file(path)


def test_policy_round_trip(tmp_path):
    path = tmp_path / "p.json"
    files.write_policy(path, [s % 4 for s in range(16)], q=np.zeros((16, 4)), env="table")
    saved = json.loads(path.read_text())
    assert saved["format"] == files.POLICY_FORMAT and saved["env"] == "table"
    np.testing.assert_array_equal(files.read_policy(path), np.arange(16) % 4)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "not found"),
        ("", "empty"),
        ("{", "malformed JSON"),
        ('{"Q": []}', 'no "policy" key'),
        ("[0, 1, 2]", "16 actions"),
        (json.dumps({"policy": [0] * 15 + [4]}), r"action must be in 0\.\.3, got 4"),
        (json.dumps([0] * 15 + [1.5]), "integer"),
        ("[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, NaN]", "NaN is not a finite number"),
        (json.dumps({"policy": "0" * 16}), "list of 16"),
    ],
)
def test_malformed_policy_files(tmp_path, content, message):
    path = tmp_path / "policy.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(InvalidFileError, match=message):
        files.read_policy(path)


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    path = tmp_path / "out.json"
    path.write_text("old")
    with pytest.raises(RuntimeError), files.open_output(path) as handle:
        handle.write("half")
        raise RuntimeError("interrupted")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_atomic_write_into_missing_folder_is_a_clear_error(tmp_path):
    with pytest.raises(InvalidFileError, match="does not exist"):
        files.write_json(tmp_path / "nope" / "x.json", {})


def test_atomic_writes_get_ordinary_permissions(tmp_path):
    import os

    umask = os.umask(0o022)
    try:
        files.write_json(tmp_path / "new.json", {})
        assert (tmp_path / "new.json").stat().st_mode & 0o777 == 0o644
        (tmp_path / "shared.json").write_text("{}")
        (tmp_path / "shared.json").chmod(0o664)
        files.write_json(tmp_path / "shared.json", {"a": 1})
        assert (tmp_path / "shared.json").stat().st_mode & 0o777 == 0o664
    finally:
        os.umask(umask)

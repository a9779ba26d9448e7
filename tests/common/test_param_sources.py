"""A node's parameter errors name where the value came from, as the node is started by the
graph (its config files, then extra --params-file files, then -p): a quoted string where a
number belongs in a later --params-file is an error naming the key and that file (rcl would
otherwise keep the earlier file's value without a word), and a bad -p value names the -p."""

from __future__ import annotations

import subprocess

import pytest

from graph_util import CONFIG, executable, next_domain, ros_env


def _controller(*ros_args: str) -> subprocess.CompletedProcess:
    argv = [
        str(executable("wbrd_control", "wbrd_controller")),
        "--ros-args",
        "--params-file",
        str(CONFIG / "control.yaml"),
        "--params-file",
        str(CONFIG / "robot.yaml"),
        *ros_args,
    ]
    return subprocess.run(argv, env=ros_env(next_domain()), capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("value", ['"3.0"', "'fast'", "true"])
def test_a_wrong_type_in_a_later_params_file_names_the_key_and_the_file(tmp_path, value):
    extra = tmp_path / "extra.yaml"
    extra.write_text(f"/**/wbrd_controller:\n  ros__parameters:\n    stale_limit: {value}\n")
    r = _controller("--params-file", str(extra))
    text = r.stdout + r.stderr
    assert r.returncode == 2, text
    assert "configuration error" in text and "'stale_limit'" in text and str(extra) in text, text
    assert "must be a number" in text, text
    assert "control.yaml" not in text, text  # the value that is wrong is not control.yaml's


def test_a_wrong_type_in_a_p_override_names_the_override():
    r = _controller("-p", "stale_limit:=soon")
    text = r.stdout + r.stderr
    assert r.returncode == 2, text
    assert "-p stale_limit:=soon" in text and "control.yaml" not in text, text


def test_a_range_error_in_a_p_override_names_the_override():
    r = _controller("-p", "stale_limit:=-1.0")
    text = r.stdout + r.stderr
    assert r.returncode == 2, text
    assert "-p stale_limit:=-1.0" in text and "'stale_limit'" in text, text

"""``--board`` and ``--firmware`` (graph mode hil): what the launcher accepts and what the
twin's command line then carries (``hil.board``, ``hil.firmware``: wbrd_sim.board_tap)."""

import pytest

from graph_util import ROOT
from wbrd_launch import graph_plan, launcher

ELF = ROOT / "firmware" / "build" / "lm3s6965-hil" / "wbrd_fw.elf"


def _sim_argv(*args):
    s = launcher.parse_args(["hil", *args], environ={})
    (sim,) = [n for n in graph_plan.plan("hil", s.options) if n.name == "wbrd_sim"]
    return list(sim.argv)


@pytest.mark.parametrize("board", ["qemu", "tm4c-emu"])
def test_board_reaches_the_twin(board):
    argv = _sim_argv("--board", board)
    assert f'hil.board:="{board}"' in argv
    assert not any(a.startswith("hil.firmware") for a in argv)


def test_firmware_reaches_the_twin(tmp_path):
    elf = tmp_path / "fw.elf"
    elf.write_bytes(b"\x7fELF")
    argv = _sim_argv("--board", "qemu", "--firmware", str(elf))
    assert f'hil.firmware:="{elf}"' in argv


def test_no_board_is_the_twins_own_board():
    assert not any(a.startswith("hil.board") for a in _sim_argv())


@pytest.mark.parametrize(
    "args, message",
    [
        (["hil", "--board", "/dev/does-not-exist"], "--board must be qemu, tm4c-emu or a serial port"),
        (["sim", "--board", "qemu"], "--board is a hil option"),
        (["hil", "--firmware", str(ELF)], "--firmware goes with --board qemu or tm4c-emu"),
        (["hil", "--board", "qemu", "--firmware", "/nonexistent.elf"], "does not exist"),
    ],
)
def test_bad_board_options_are_usage_errors(args, message):
    with pytest.raises(launcher.UsageError, match=message.replace("(", r"\(")):
        launcher.parse_args(args, environ={})

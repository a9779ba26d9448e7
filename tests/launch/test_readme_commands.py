"""The docs' paths, commands and figures are real: every file or executable they name exists
in a set-up checkout (outputs the documented commands write excepted); every command of a
```bash block runs from the directory the block is in (a ``cd`` moves it: the paths its
arguments name exist from there, its program exists); every ``ros2_ws/wbrd_graph.sh``
command line in a code block is accepted by the launcher; and every config figure quoted as
`` `file.yaml: key` = value `` is the value in config/. (The tuning recipe once named
``.venv/bin/wbrd_tune``, where nothing is installed; the full-install block called
repository-root paths after ``cd ros2_ws``; the prose said 15 rad/s for an observer
bandwidth that config/control.yaml had moved to 17.334.)"""

import re
import shlex
from pathlib import Path

import pytest
import yaml

from graph_util import CONFIG, ROOT
from wbrd_common import config as cfg
from wbrd_launch import launcher

DOCS = [ROOT / "README.md", ROOT / "benchmarks" / "README.md", ROOT / "firmware" / "README.md"]
DOCS += sorted((ROOT / "src").glob("*/README.md")) + sorted((ROOT / "docs").glob("*.md"))
PATH = re.compile(
    r"(?<![\w/.-])(\.venv/(?:bin|lib)/[\w./-]+|(?:scripts|benchmarks|ros2_ws|config|firmware|tests|src|bags)/[\w./-]+)"
)
# written by a documented command, not shipped: wbrd_tune --write-best, wbrd_calibrate --out
OUTPUTS = {"config/tuned_hadrc.yaml", "config/vision_calibration.yaml"}
OUTPUT_DIRS = ("bags/runs/", "firmware/build/")  # the walks' bags, the firmware build
PLACEHOLDER = re.compile(r"NAME|\*|_$")


def _paths():
    out = set()
    for doc in DOCS:
        for m in PATH.finditer(doc.read_text()):
            p = m.group(1).rstrip(".,:;)")
            if p not in OUTPUTS and not p.startswith(OUTPUT_DIRS) and not PLACEHOLDER.search(p):
                out.add((doc.relative_to(ROOT).as_posix(), p))
    return sorted(out)


def test_the_docs_name_paths_at_all():
    paths = {p for _, p in _paths()}
    assert {".venv/lib/wbrd_lab/wbrd_tune", "scripts/walk_twin.sh", "config/bridge.yaml"} <= paths


@pytest.mark.parametrize("doc,path", _paths())
def test_every_path_the_docs_name_exists(doc, path):
    assert (ROOT / path).exists(), f"{doc} names {path}, which does not exist"


def _graph_commands():
    """Each ``ros2_ws/wbrd_graph.sh`` line of a fenced bash block: its arguments, with the
    optional ``[...]`` parts given (they must parse too) and comments cut."""
    out = []
    for doc in DOCS:
        for block in re.findall(r"```bash\n(.*?)```", doc.read_text(), re.S):
            for line in block.replace("\\\n", " ").splitlines():
                line = line.split("#")[0].strip()
                if line.startswith("ros2_ws/wbrd_graph.sh"):
                    line = re.sub(r"\[([^\]]*)\]", r"\1", line).rstrip("&").strip()
                    out.append((doc.relative_to(ROOT).as_posix(), shlex.split(line)[1:]))
    return out


def test_the_docs_show_graph_commands():
    assert len(_graph_commands()) >= 3


@pytest.mark.parametrize(
    "doc,args", _graph_commands(), ids=lambda v: " ".join(v) if isinstance(v, list) else v
)
def test_every_graph_command_in_the_docs_parses(doc, args, tmp_path):
    # the files a command expects to exist (a port, a params file written by an earlier line)
    for opt in ("--port", "--params", "--params-file", "--bag"):
        for i, a in enumerate(args[:-1]):
            if a == opt and not (ROOT / args[i + 1]).exists():
                stand_in = tmp_path / args[i + 1].replace("/", "_")
                stand_in.write_text("/**:\n  ros__parameters: {}\n" if opt.startswith("--params") else "")
                args[i + 1] = str(stand_in)
    settings = launcher.parse_args(args, environ={})
    assert settings.mode in ("sim", "hw", "hil", "replay"), (doc, args)


# ------------------------------------------------------------ commands, from their directory
# Programs a block may call that are not files of the checkout.
PROGRAMS = {
    "bash",
    "cd",
    "source",
    "ros2",
    "colcon",
    "make",
    "sudo",
    "echo",
    "export",
    "wait",
    "pip",
    "python3",
    "setserial",
    "kill",
    "node",
}
# Options whose value a command writes (or a pyserial URL / database address), not reads.
WRITES = {
    "--out",
    "--write-best",
    "--storage",
    "--report",
    "--trace",
    "--link",
    "--log-dir",
    "--bag-dir",
    "--overlay-dir",
    "--masks-dir",
    "--plot",
    "--baseline",
    "--port",
}
BUILT = ("install/", "build/", "log/")  # made by the block's own colcon build


def _block_commands():
    """(doc, block number, directory, argv) of every command of every ```bash block, the
    directory following the block's ``cd``s (from the repository root)."""
    out = []
    for doc in DOCS:
        for n, block in enumerate(re.findall(r"```bash\n(.*?)```", doc.read_text(), re.S)):
            cwd = ROOT
            for line in block.replace("\\\n", " ").splitlines():
                line = re.sub(r"\[([^\]]*)\]", r"\1", line.split(" #")[0]).strip()
                if not line or line.startswith("#"):
                    continue
                for cmd in re.split(r"&&|;|\|", line):
                    argv = shlex.split(cmd.strip().rstrip("&").strip())
                    if not argv:
                        continue
                    if argv[0] == "cd":
                        cwd = (cwd / argv[1]).resolve()
                        continue
                    out.append((doc.relative_to(ROOT).as_posix(), n, cwd, argv))
    return out


def _is_read_path(arg: str) -> bool:
    return (
        "/" in arg
        and not arg.startswith(("/", "-", "~"))
        and not re.search(r"[:=<>$*]|\bNAME\b|PATH|DIR", arg)
        and not arg.startswith(BUILT)
    )


def test_the_docs_show_commands_in_blocks():
    cmds = _block_commands()
    assert len(cmds) >= 20
    assert any(c[2] == ROOT / "ros2_ws" for c in cmds)  # the full-install block's cd ros2_ws


@pytest.mark.parametrize(
    "doc,n,cwd,argv", _block_commands(), ids=lambda v: " ".join(v) if isinstance(v, list) else str(v)
)
def test_every_command_in_a_block_runs_from_its_directory(doc, n, cwd, argv):
    program = argv[0]
    if program not in PROGRAMS:
        assert (cwd / program).exists(), f"{doc} block {n}: {program} does not exist in {cwd}"
    for i, arg in enumerate(argv[1:], 1):
        if argv[i - 1] in WRITES or (program in ("bash", "sudo") and i == 1 and not _is_read_path(arg)):
            continue
        if program in PROGRAMS and program not in ("bash", "source", "ros2", "make", "python3", "node"):
            continue
        if arg in OUTPUTS or arg.startswith(OUTPUT_DIRS):
            continue
        if _is_read_path(arg) and Path(arg).suffix not in (".png", ".json", ".jsonl", ".journal", ".db"):
            assert (cwd / arg).exists(), f"{doc} block {n}: {' '.join(argv)}: {arg} does not exist in {cwd}"


# ------------------------------------------------------------ config figures quoted in prose
FIGURE = re.compile(r"`(\w+\.yaml): ([\w.]+)`\s+=\s+(-?[0-9][0-9.e+-]*)")


def _figures():
    out = []
    for doc in DOCS:
        for m in FIGURE.finditer(doc.read_text()):
            out.append((doc.relative_to(ROOT).as_posix(), m.group(1), m.group(2), m.group(3).rstrip(".")))
    return out


def _config_value(file: str, key: str):
    """``key`` (dotted) in any section of config/``file``."""
    doc = yaml.safe_load((CONFIG / file).read_text())
    for section in doc.values():
        flat = cfg.flatten((section or {}).get("ros__parameters") or {})
        if key in flat:
            return flat[key]
    raise KeyError(f"{key} is in no section of config/{file}")


def test_the_docs_quote_config_figures_by_key():
    keys = {(f, k) for _, f, k, _ in _figures()}
    assert {("control.yaml", "hadrc.wo"), ("robot.yaml", "rates.control_period")} <= keys


@pytest.mark.parametrize("doc,file,key,quoted", _figures())
def test_every_quoted_config_figure_is_the_config_value(doc, file, key, quoted):
    value = _config_value(file, key)
    values = value if isinstance(value, list) else [value]
    assert values and all(float(v) == float(quoted) for v in values), (
        f"{doc} quotes {file}: {key} = {quoted}, config/{file} holds {value}"
    )

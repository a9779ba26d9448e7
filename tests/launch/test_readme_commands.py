"""The READMEs' paths and graph commands are real: every file or executable they name exists
in a set-up checkout (outputs the documented commands write excepted), and every
``ros2_ws/wbrd_graph.sh`` command line in a code block is accepted by the launcher. (The
tuning recipe once named ``.venv/bin/wbrd_tune``, where nothing is installed, and an option
the graph script did not take.)"""

import re
import shlex

import pytest

from graph_util import ROOT
from wbrd_common import launcher

DOCS = [ROOT / "README.md", ROOT / "benchmarks" / "README.md", ROOT / "firmware" / "README.md"]
DOCS += sorted((ROOT / "src").glob("*/README.md"))
PATH = re.compile(
    r"(?<![\w/.-])(\.venv/(?:bin|lib)/[\w./-]+|(?:scripts|benchmarks|ros2_ws|config|firmware|tests|src|bags)/[\w./-]+)"
)
# written by a documented command, not shipped: wbrd_tune --write-best, wbrd_calibrate --out
OUTPUTS = {"config/tuned_hadrc.yaml", "config/vision_calibration.yaml"}
PLACEHOLDER = re.compile(r"NAME|\*|_$")


def _paths():
    out = set()
    for doc in DOCS:
        for m in PATH.finditer(doc.read_text()):
            p = m.group(1).rstrip(".,:;)")
            if p not in OUTPUTS and not PLACEHOLDER.search(p):
                out.add((doc.relative_to(ROOT).as_posix(), p))
    return sorted(out)


def test_the_docs_name_paths_at_all():
    paths = {p for _, p in _paths()}
    assert {".venv/lib/wbrd_sim/wbrd_tune", "scripts/walk_twin.sh", "config/bridge.yaml"} <= paths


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

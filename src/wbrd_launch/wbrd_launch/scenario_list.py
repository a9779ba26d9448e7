"""The scenario listing of the launcher (``wbrd_graph.sh --list-scenarios``): every twin
scenario in ``config/scenarios/`` by the name ``--scenario NAME`` takes, with the first
sentence of the file's header comment. Pure (no rclpy). The lookup of a name stays
``wbrd_common.scenarios.resolve_scenario``, shared with the twin.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import List, Optional, Tuple

from wbrd_common.scenarios import scenario_names, scenarios_dir

WIDTH = 90  # characters of a summary


def summary(path: Path) -> str:
    """The first sentence of the file's leading comment block ("" if it has none)."""
    words: List[str] = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        words.append(line.lstrip("#").strip())
    text = re.sub(r"^Twin scenario:\s*", "", " ".join(words))
    m = re.match(r"(.+?[.:])(\s|$)", text)
    text = (m.group(1) if m else text).rstrip(".:")
    return text if len(text) <= WIDTH else text[: WIDTH - 3].rsplit(" ", 1)[0] + " ..."


def scenarios(config: Optional[os.PathLike | str] = None) -> List[Tuple[str, str]]:
    """(name, summary) of every scenario in ``config/scenarios/``, by name."""
    folder = scenarios_dir(config)
    return [(name, summary(folder / f"{name}.yaml")) for name in scenario_names(config)]


def listing(config: Optional[os.PathLike | str] = None) -> str:
    """What ``--list-scenarios`` prints: the folder, then one scenario per line."""
    rows = scenarios(config)
    width = max((len(n) for n, _ in rows), default=0)
    lines = [f"# twin scenarios in {scenarios_dir(config)}/ (sim, hil: --scenario NAME)"]
    lines += [f"{name:<{width}}  {text}" for name, text in rows]
    return "\n".join(lines) + "\n"

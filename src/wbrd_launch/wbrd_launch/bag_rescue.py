"""After the recorder died: recover the run's bag before the launcher exits (the same work as
``wbrd_bag recover DIR``, :func:`wbrd_bag.recover.recover`), so that a recorder killed
mid-walk (SIGKILL, OOM, a crash) leaves a bag every reader opens without a manual step.

The run's bags are the folders of the recorder's output directory modified since the run
started with at least one .mcap file that lacks its footer; complete bags are left alone.
Pure (no rclpy): the launcher calls :func:`rescue` from its process supervisor.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, List

from wbrd_bag.bag_reader import bag_files, is_complete
from wbrd_bag.recover import recover


def torn_bags(bag_dir: Path, since: float) -> List[Path]:
    """Bag folders under ``bag_dir`` touched at or after ``since`` (epoch s) with a torn file."""
    out: List[Path] = []
    root = Path(bag_dir)
    if not root.is_dir():
        return out
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        files = bag_files(folder)
        if not files or max(f.stat().st_mtime for f in files) < since:
            continue
        if any(not is_complete(f) for f in files):
            out.append(folder)
    return out


def rescue(bag_dir: Path, since: float, say: Callable[[str], None]) -> List[dict]:
    """Recover every torn bag of this run (:func:`torn_bags`); one line each through ``say``."""
    done = []
    for folder in torn_bags(bag_dir, since):
        try:
            report = recover(folder)
        except (OSError, ValueError) as exc:
            say(f"the recorder died and its bag {folder} could not be recovered: {exc}")
            continue
        say(
            f"the recorder died: recovered its bag {folder} ({report['message_count']} messages; "
            "the torn files are kept as *.torn)"
        )
        done.append(report)
    return done

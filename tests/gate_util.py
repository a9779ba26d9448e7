"""Running a set-up gate of scripts/test.sh (scripts/firmware_toolchain.sh, scripts/setup_node.sh)
as if what it checks were missing: a PATH of links to ``tools`` only, so the commands it looks
for are hidden and apt-get cannot run; CI and WBRD_NO_SKIPS unset unless given."""

import os
import shutil
import subprocess
from pathlib import Path
from typing import Sequence


def path_of(tmp_path: Path, tools: Sequence[str]) -> str:
    """A folder of links to ``tools`` (those found on this PATH), for PATH."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for t in tools:
        found = shutil.which(t)
        if found:
            (bin_dir / t).symlink_to(found)
    return str(bin_dir)


def run_gate(gate: Path, tmp_path: Path, tools: Sequence[str], **env: str) -> subprocess.CompletedProcess:
    e = {k: v for k, v in os.environ.items() if k not in ("CI", "WBRD_NO_SKIPS")}
    e.update(PATH=path_of(tmp_path, tools), **env)
    return subprocess.run(
        [shutil.which("bash") or "/bin/bash", str(gate)], capture_output=True, text=True, env=e, timeout=60
    )

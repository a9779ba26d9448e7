"""The one scenario (and profile) lookup: a twin scenario is a params file, given as a path or
as a bare name in ``config/scenarios/`` (``.yaml`` optional); a profile (``--profile``, e.g.
``first_walk``) is the same for ``config/profiles/``: a params file for every node it names.

Pure (no rclpy): the launcher checks ``--scenario`` with it before any node starts, and the
twin (``wbrd_sim.params``, the sim node's ``scenario`` parameter and ``~/load_scenario``)
loads with it, so both accept and refuse the same names.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import List, Optional

from .config import ConfigError, config_dir


def scenarios_dir(config: Optional[os.PathLike | str] = None) -> Path:
    """``<config>/scenarios`` (``config`` defaults to :func:`wbrd_common.config.config_dir`)."""
    return Path(config if config is not None else config_dir()) / "scenarios"


def scenario_names(config: Optional[os.PathLike | str] = None) -> List[str]:
    """The bare names available in ``config/scenarios/`` (file names without ``.yaml``)."""
    return _names(scenarios_dir(config))


def resolve_scenario(scenario: str, config: Optional[os.PathLike | str] = None) -> Path:
    """A path to an existing file, or a bare name looked up in ``config/scenarios/``
    (``.yaml`` optional). ConfigError naming the known scenarios otherwise."""
    return _resolve("scenario", scenario, scenarios_dir(config))


def profiles_dir(config: Optional[os.PathLike | str] = None) -> Path:
    """``<config>/profiles``."""
    return Path(config if config is not None else config_dir()) / "profiles"


def profile_names(config: Optional[os.PathLike | str] = None) -> List[str]:
    """The bare names available in ``config/profiles/``."""
    return _names(profiles_dir(config))


def _names(folder: Path) -> List[str]:
    return sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []


def resolve_profile(profile: str, config: Optional[os.PathLike | str] = None) -> Path:
    """As :func:`resolve_scenario`, in ``config/profiles/``."""
    return _resolve("profile", profile, profiles_dir(config))


def _resolve(kind: str, name: str, folder: Path) -> Path:
    p = Path(name)
    if p.is_file():
        return p
    for cand in (folder / name, folder / f"{name}.yaml"):
        if cand.is_file():
            return cand
    names = _names(folder)
    raise ConfigError(
        f"{kind} file not found: '{name}' is neither a file nor a name in {folder}/ "
        f"(known: {', '.join(names) or 'none'})"
    )

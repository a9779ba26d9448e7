"""The ROS parameter files in ``config/``, read without rclpy: where they are, one node's
section of a file, the merge rule of later files, the dotted ROS names. No schema here (the
schemas are ``typed_config`` dataclasses; ``config`` builds the robot facts from them).

The files are ordinary ROS 2 ``--params-file`` YAML: a ``/**`` section for facts every
node shares (``robot.yaml``) and one section per node name.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional

import yaml

from . import contract
from .errors import ConfigError


def config_dir() -> Path:
    """Where the parameter files live.

    ``$WBRD_CONFIG_DIR`` if set; else the repository's ``config/`` (source checkout, editable
    or symlink install); else ``share/wbrd_common/config`` of an installed workspace.
    """
    env = os.environ.get("WBRD_CONFIG_DIR")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "config" / "robot.yaml").is_file() and (parent / "src").is_dir():
            return parent / "config"
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("wbrd_common")) / "config"
    except Exception as exc:  # pragma: no cover - depends on the install
        raise ConfigError("cannot find config/: set WBRD_CONFIG_DIR") from exc


def _merge(dst: Dict[str, Any], src: Mapping[str, Any]) -> Dict[str, Any]:
    """Merge ``src`` into ``dst`` in place (nested mappings merged, later values win)."""
    for key, val in src.items():
        if isinstance(val, Mapping) and isinstance(dst.get(key), dict):
            _merge(dst[key], val)
        else:
            dst[key] = copy.deepcopy(dict(val) if isinstance(val, Mapping) else val)
    return dst


def merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> Dict[str, Any]:
    """A nested copy of ``base`` with ``over`` merged in (over wins): the rule by which
    later parameter files override earlier ones."""
    return _merge(copy.deepcopy(dict(base)), over)


def _section_matches(key: str, node_name: str) -> bool:
    key = key.strip("/")
    return key in ("**", node_name) or key.endswith("/" + node_name) or key == "**/" + node_name


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: ~10x faster to parse
_YAML_CACHE: Dict[tuple, Any] = {}


def _read_yaml(path: Path) -> Any:
    """A YAML file's document (a fresh copy), parsed once per content: a process reads
    robot.yaml once for every node configuration it builds."""
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    doc = _YAML_CACHE.get(key)
    if doc is None:
        with open(path) as fh:
            doc = yaml.load(fh, Loader=_LOADER) or {}
        if len(_YAML_CACHE) > 64:
            _YAML_CACHE.clear()
        _YAML_CACHE[key] = doc
    return copy.deepcopy(doc)


def load_param_file(path: os.PathLike | str, node_name: str) -> Dict[str, Any]:
    """Nested parameters of ``node_name`` in one file (``/**`` first, then the node's)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"parameter file not found: {path}")
    doc = _read_yaml(path)
    if not isinstance(doc, Mapping):
        raise ConfigError(f"{path}: top level must be a mapping of node names")
    out: Dict[str, Any] = {}
    keys = sorted(doc, key=lambda k: 0 if str(k).strip("/") == "**" else 1)
    for key in keys:
        if _section_matches(str(key), node_name):
            sec = doc[key]
            if not isinstance(sec, Mapping) or "ros__parameters" not in sec:
                raise ConfigError(f"{path}: section {key!r} has no ros__parameters")
            _merge(out, sec["ros__parameters"] or {})
    return out


def load_node_params(
    node_name: str, extra_files: Iterable[os.PathLike | str] = (), cfg_dir: Optional[Path] = None
) -> Dict[str, Any]:
    """robot.yaml + the node's own file + extra files (later files win)."""
    cfg_dir = Path(cfg_dir) if cfg_dir else config_dir()
    files = [cfg_dir / "robot.yaml"]
    own = contract.NODE_CONFIG.get(node_name)
    if own:
        files.append(cfg_dir / own)
    files.extend(Path(f) for f in extra_files)
    out: Dict[str, Any] = {}
    for f in files:
        _merge(out, load_param_file(f, node_name))
    return out


def flatten(params: Mapping[str, Any], prefix: str = "") -> Dict[str, Any]:
    """{'robot': {'link_lengths': [...]}} -> {'robot.link_lengths': [...]} (ROS names)."""
    out: Dict[str, Any] = {}
    for key, val in params.items():
        name = f"{prefix}{key}"
        if isinstance(val, Mapping):
            out.update(flatten(val, name + "."))
        else:
            out[name] = val
    return out


def unflatten(flat: Mapping[str, Any]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for name, val in flat.items():
        cur = out
        parts = name.split(".")
        for p in parts[:-1]:
            cur = cur.setdefault(p, {})
        cur[parts[-1]] = val
    return out

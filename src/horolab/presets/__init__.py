"""The built-in configurations (one TOML file each, ``horolab simulate --preset NAME``)."""

from __future__ import annotations

from importlib import resources


def preset_names() -> list[str]:
    """Names of the built-in presets."""
    files = resources.files(__name__)
    return sorted(p.name[: -len(".toml")] for p in files.iterdir() if p.name.endswith(".toml"))


def preset_text(name: str) -> str:
    """The TOML text of preset ``name`` (one of :func:`preset_names`)."""
    return (resources.files(__name__) / f"{name}.toml").read_text("utf-8")

"""Sphinx extension: every documented public object's docstring is checked.

numpydoc's validator (:func:`numpydoc.validate.validate`) runs on every object autodoc
documents, for three checks:

- GL08, the object has no docstring (an override inherits its base's, as autodoc
  shows it);
- PR01, a parameter of the signature is not documented;
- PR02, a documented parameter is not in the signature.

Each failure is a Sphinx warning, and ``make docs`` builds with warnings as errors.
One adaptation: a dataclass's constructor parameters are its fields, which a result
class documents under *Attributes* (the numpy convention for result objects), so for
a dataclass an *Attributes* entry counts as documenting that parameter.

Scope. GL08 holds everywhere. PR01 and PR02 hold in the modules of ``STRICT`` (the
entry points: the top-level API, the model and the sweep); elsewhere their findings are
counted and printed at the end of the build, not yet enforced, because many of those
docstrings describe their arguments in prose. Add a module to ``STRICT`` once its
docstrings pass.
"""

from __future__ import annotations

import dataclasses
import inspect
import re

from numpydoc.docscrape import ClassDoc
from numpydoc.validate import validate
from sphinx.util import logging

logger = logging.getLogger(__name__)

CHECKS = {"GL08", "PR01", "PR02"}
#: Where PR01 and PR02 are enforced: these names, and everything under them.
STRICT = (
    "horolab.simulate",
    "horolab.load_preset",
    "horolab.apply_set",
    "horolab.clock_from_config",
    "horolab.clock_to_config",
    "horolab.SimulationResult",
    "horolab.model",
    "horolab.sweep",
)
_unenforced: list[str] = []
#: Members whose docstring the enclosing class's covers.
EXEMPT = re.compile(r"\.(__init__|__post_init__|__repr__|__call__)$")
_seen: set[str] = set()


def _attribute_names(obj) -> set[str]:
    try:
        doc = ClassDoc(obj, config={"show_class_members": False})
    except Exception:  # a docstring numpydoc cannot parse is reported by PR01 below
        return set()
    names = set()
    for item in list(doc["Attributes"]) + list(doc["Parameters"]):
        for n in item.name.split(","):
            names.add(n.strip().lstrip("*"))
    return names


def _params_of(message: str) -> set[str]:
    m = re.search(r"\{(.*)\}", message)
    return {p.strip().strip("'\"") for p in m.group(1).split(",")} if m else set()


def check(app, what, name, obj, options, lines) -> None:
    """Validate one documented object; warn once per failing check."""
    if what not in {"function", "class", "method"} or name in _seen or EXEMPT.search(name):
        return
    if name.rsplit(".", 1)[-1].startswith("_"):
        return
    _seen.add(name)
    try:
        result = validate(name)
    except Exception as exc:  # not importable by its documented name
        logger.warning(f"horolab docstring check: cannot validate {name}: {exc}")
        return
    for code, message in result["errors"]:
        if code not in CHECKS:
            continue
        if code == "GL08" and inspect.getdoc(obj):
            continue  # an override shows (and inherits) the checked docstring of its base
        if code == "PR01" and inspect.isclass(obj) and getattr(obj, "_is_protocol", False):
            continue  # a Protocol is not constructed: its members are the interface
        if code == "PR01" and inspect.isclass(obj) and dataclasses.is_dataclass(obj):
            missing = {p for p in _params_of(message) if not p.startswith("_")}
            missing -= _attribute_names(obj)
            if not missing:
                continue
            message = f"Parameters {sorted(missing)} not documented (nor as Attributes)"
        if code != "GL08" and not _strict(name):
            _unenforced.append(f"{name}: {code}")
            continue
        logger.warning(f"{name}: {code}: {message}", type="horolab", subtype="docstring")


def _strict(name: str) -> bool:
    return any(name == s or name.startswith(s + ".") for s in STRICT)


def report(app, exc) -> None:
    """At the end of the build: how many findings lie outside the enforced scope."""
    if _unenforced:
        mods = sorted({".".join(n.split(":")[0].split(".")[:2]) for n in _unenforced})
        logger.info(
            f"horolab docstring check: {len(_unenforced)} parameter findings (PR01/PR02) "
            f"not enforced, in {', '.join(mods)}"
        )


def setup(app):
    app.connect("autodoc-process-docstring", check)
    app.connect("build-finished", report)
    return {"parallel_read_safe": True, "version": "1"}

"""Sphinx extension: every documented public object's docstring is checked.

numpydoc's validator (:func:`numpydoc.validate.validate`) runs on every object autodoc
documents, for three checks:

- GL08, the object has no docstring;
- PR01, a parameter of the signature is not documented;
- PR02, a documented parameter is not in the signature.

Each failure is a Sphinx warning, and ``make docs`` builds with warnings as errors.
One adaptation: a dataclass's constructor parameters are its fields, which a result
class documents under *Attributes* (the numpy convention for result objects), so for
a dataclass an *Attributes* entry counts as documenting that parameter.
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
        if code == "PR01" and inspect.isclass(obj) and dataclasses.is_dataclass(obj):
            missing = _params_of(message) - _attribute_names(obj)
            if not missing:
                continue
            message = f"Parameters {sorted(missing)} not documented (nor as Attributes)"
        logger.warning(f"{name}: {code}: {message}", type="horolab", subtype="docstring")


def setup(app):
    app.connect("autodoc-process-docstring", check)
    return {"parallel_read_safe": True, "version": "1"}

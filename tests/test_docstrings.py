"""Every public function, class and method of the documented stages has a docstring (python-control's
rule); the modules say what they are."""

import importlib
import inspect
import pathlib
import pkgutil

import pytest

import driftless

PACKAGES = ("driftless.pipeline", "driftless.config", "driftless.schema", "driftless.arc", "driftless.arcs",
            "driftless.stability", "driftless.planning", "driftless.walk", "driftless.policy", "driftless.cache",
            "driftless.gaits", "driftless.experiments", "driftless.control.law")


def _modules():
    for name in PACKAGES:
        mod = importlib.import_module(name)
        yield mod
        if hasattr(mod, "__path__"):
            for info in pkgutil.iter_modules(mod.__path__, name + "."):
                yield importlib.import_module(info.name)


def _public(mod):
    for name, obj in vars(mod).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
            continue
        if inspect.isfunction(obj):
            yield f"{mod.__name__}.{name}", obj
        elif inspect.isclass(obj):
            yield f"{mod.__name__}.{name}", obj
            for mname, member in vars(obj).items():
                if mname.startswith("_"):
                    continue
                fn = member.fget if isinstance(member, property) else getattr(member, "func", member)
                if isinstance(member, (classmethod, staticmethod)):
                    fn = member.__func__
                if inspect.isfunction(fn):
                    yield f"{mod.__name__}.{name}.{mname}", fn


def test_every_public_function_is_documented():
    missing = sorted({q for mod in _modules() for q, obj in _public(mod) if not (obj.__doc__ or "").strip()})
    assert not missing, f"{len(missing)} public functions without a docstring: {missing}"


@pytest.mark.parametrize("mod", list(_modules()), ids=lambda m: m.__name__)
def test_every_module_has_a_docstring(mod):
    assert (mod.__doc__ or "").strip()


def test_docstrings_point_inside_the_repository():
    """References go to docs/architecture.md, never to a design file outside the repository."""
    root = pathlib.Path(driftless.__file__).parent
    bad = [str(f.relative_to(root)) for f in root.rglob("*.py") if "DESIGN §" in f.read_text() or
           "shared/" in f.read_text()]
    assert not bad

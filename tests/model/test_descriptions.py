"""Every model field's description is the docstring written below it, as pydantic's own
`use_attribute_docstrings` reads it (an ast walk of the class's source): the reference for
model._base's line scan."""

import importlib
import inspect
import pkgutil

import pytest
from pydantic._internal._docs_extraction import extract_docstrings_from_cls

import scaling_plane
from scaling_plane.model._base import _Model


def every_model() -> list[type[_Model]]:
    for info in pkgutil.walk_packages(scaling_plane.__path__, "scaling_plane."):
        if ".ui" not in info.name and not info.name.endswith("__main__"):  # pages and the entry point run when imported
            importlib.import_module(info.name)
    seen, todo = [], [_Model]
    while todo:
        for sub in todo.pop().__subclasses__():
            seen.append(sub)
            todo.append(sub)
    return seen


MODELS = every_model()


def test_the_package_has_its_models():
    names = {m.__name__ for m in MODELS}
    assert {"Scenario", "Tier", "Coefficients", "Diurnal", "PriceSheet", "Axis", "HPA", "PolicySettings"} <= names


@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"{m.__module__}.{m.__qualname__}")
def test_every_field_is_described_by_its_docstring(model):
    expected = extract_docstrings_from_cls(model, use_inspect=True)
    own = {name: field.description for name, field in model.__pydantic_fields__.items() if name in model.__annotations__}
    for name, description in own.items():
        if name in expected:
            assert description == expected[name], name
        else:  # no docstring below it: whatever Field(description=...) said, or nothing
            source = inspect.getsource(model)
            assert description is None or "description=" in source, name

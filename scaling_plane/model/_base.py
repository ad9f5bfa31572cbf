"""The base of every scenario model: frozen, strict, documented field by field."""

import ast
import functools
import inspect
import sys

from pydantic import BaseModel, ConfigDict, field_validator

MAX_MAGNITUDE = 1e12
"""No number in a scenario may be larger than this in size. Far beyond any real price,
resource or rate, and small enough that the surfaces' products (price x nodes x weight,
capacity x resources) stay finite instead of overflowing to infinity."""

MIN_POSITIVE = 1e-12
"""The smallest value of a quantity that must be positive (a CPU count, a capacity, a limit):
its reciprocal and its products stay finite and non-zero."""


@functools.cache
def _module_docstrings(module: str) -> dict[str, dict[str, str]]:
    """Class qualname -> {attribute: the docstring right below it}, for every class of `module`."""
    try:
        tree = ast.parse(inspect.getsource(sys.modules[module]))
    except (OSError, TypeError, KeyError):  # no source (a frozen or compiled-only module)
        return {}
    found: dict[str, dict[str, str]] = {}

    def visit(body, prefix: str) -> None:
        for node in body:
            if isinstance(node, ast.ClassDef):
                qualname = f"{prefix}{node.name}"
                docs = found.setdefault(qualname, {})
                for stmt, after in zip(node.body, node.body[1:]):
                    target = stmt.target if isinstance(stmt, ast.AnnAssign) else (
                        stmt.targets[0] if isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 else None)
                    if (isinstance(target, ast.Name) and isinstance(after, ast.Expr)
                            and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str)):
                        docs[target.id] = inspect.cleandoc(after.value.value)
                visit(node.body, f"{qualname}.")

    visit(tree.body, "")
    return found


def attribute_docstrings(module: str, qualname: str) -> dict[str, str]:
    return _module_docstrings(module).get(qualname, {})


def check_magnitude(value: float) -> None:
    if abs(value) > MAX_MAGNITUDE:
        raise ValueError(f"must be at most {MAX_MAGNITUDE:g} in size (got {value:.15g})")


class _Model(BaseModel):
    model_config = ConfigDict(
        frozen=True,
        extra="forbid",
        allow_inf_nan=False,
        # Validators and schemas are built when first used, not at import: a command that
        # validates a scenario builds the scenario's models only.
        defer_build=True,
    )

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs) -> None:
        """Each field's description is the docstring written below it (what pydantic's
        use_attribute_docstrings does, from one parse per module instead of a search through
        the stack and a parse per class: a fifth of the command line's start-up)."""
        super().__pydantic_init_subclass__(**kwargs)
        docs = attribute_docstrings(cls.__module__, cls.__qualname__)
        for name, field in cls.__pydantic_fields__.items():
            if field.description is None and name in docs:
                field.description = docs[name]

    @field_validator("*", mode="after")
    @classmethod
    def _not_astronomical(cls, value):
        if isinstance(value, float):
            check_magnitude(value)
        elif isinstance(value, tuple) and value and isinstance(value[0], float):
            for v in value:  # a trace: name the first value out of range
                check_magnitude(v)
        return value

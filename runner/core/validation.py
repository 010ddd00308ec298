"""Two checks every schema model runs (through `config.Strict`): typed numbers, and every error at once.

- `number_problems(annotation, value)`: YAML's booleans and strings are not numbers (pydantic's lax
  mode would read `'5'` as 5.0 and `true` as 1), an integer field takes no float, and a boolean field
  takes only `true`/`false`. Lists stay welcome where a tuple is declared, ints where a float is.
- `partial_model_problems(cls, data, errors)`: when some fields are invalid pydantic skips the model's
  cross-field validators; this runs each of them on the valid fields and keeps the ones that do not
  read an invalid field.
"""

from __future__ import annotations

import copy
import functools
import inspect
import re
import types
import typing
from typing import Annotated, Any, Union

from pydantic import TypeAdapter, ValidationError

Loc = tuple


def _unwrap(annotation: Any) -> tuple[Any, list[Any]]:
    """(annotation without Annotated, its metadata)."""
    if typing.get_origin(annotation) is Annotated:
        base, *metadata = typing.get_args(annotation)
        inner, more = _unwrap(base)
        return inner, [*metadata, *more]
    return annotation, []


def _kind(value: Any) -> str:
    return "a boolean" if isinstance(value, bool) else "a string" if isinstance(value, str) else "a number"


#: A number in exponent notation without a '.', which YAML 1.1 (PyYAML) reads as text: 1e9, -2E-3.
_BARE_EXPONENT = re.compile(r"[-+]?[0-9]+[eE][-+]?[0-9]+")


def _exponent_hint(value: Any) -> str:
    """For '1e9': YAML read it as text; say how to write it as a number (1.0e9)."""
    if isinstance(value, str) and _BARE_EXPONENT.fullmatch(value.strip()):
        mantissa, _, exponent = value.strip().lower().partition("e")
        return f"; YAML reads exponents without a '.' as text: write {mantissa}.0e{exponent}"
    return ""


def number_problems(
    annotation: Any, value: Any, loc: Loc = (), top_parsed: bool = False
) -> list[tuple[Loc, str]]:
    """Where `value` gives a boolean or a string for a number (or a non-bool for a bool) of `annotation`.

    `top_parsed`: the field has its own parser for strings at its top level (a colour name, 'WxH').
    """
    annotation, metadata = _unwrap(annotation)
    parsed_here = top_parsed or any(type(m).__name__ == "BeforeValidator" for m in metadata)
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if annotation is bool:
        if not isinstance(value, bool):
            return [(loc, f"must be true or false (got {_kind(value)}: {value!r})")]
        return []
    if annotation in (int, float):
        if isinstance(value, str) and parsed_here:
            return []
        if isinstance(value, (bool, str)):
            return [(loc, f"must be a number, not {_kind(value)} (got {value!r}{_exponent_hint(value)})")]
        if annotation is int and isinstance(value, float):
            return [(loc, f"must be a whole number written without a decimal point (got {value!r})")]
        return []
    if origin in (Union, types.UnionType):
        members = [a for a in args if a is not type(None)]
        if value is None or len(members) != 1:
            return []
        return number_problems(members[0], value, loc, parsed_here)
    if isinstance(value, str) and parsed_here:
        return []
    if origin is tuple and isinstance(value, (list, tuple)):
        items = [args[0]] * len(value) if len(args) == 2 and args[1] is Ellipsis else args
        return [
            p
            for i, (a, v) in enumerate(zip(items, value, strict=False))
            for p in number_problems(a, v, loc + (i,))
        ]
    if origin is list and isinstance(value, list) and args:
        return [p for i, v in enumerate(value) for p in number_problems(args[0], v, loc + (i,))]
    if origin is dict and isinstance(value, dict) and len(args) == 2:
        return [p for k, v in value.items() for p in number_problems(args[1], v, loc + (k,))]
    return []


@functools.cache
def _adapter(cls: Any, name: str) -> TypeAdapter:
    field = copy.copy(cls.model_fields[name])
    field.validate_default = None  # a model-field setting, which a bare type warns about
    return TypeAdapter(Annotated[field.annotation, field])  # type: ignore[arg-type]  # the FieldInfo carries bounds and discriminator


def partial_model_problems(cls: Any, data: dict, errors: list[Any], context: Any) -> list[str]:
    """The messages of `cls`'s after-validators that fail on the fields of `data` that are valid."""
    checks = [d for d in cls.__pydantic_decorators__.model_validators.values() if d.info.mode == "after"]
    bad = {e["loc"][0] for e in errors if e["loc"]}
    if not checks or not bad or any(not e["loc"] for e in errors):
        return []  # the model-level checks already ran (and failed), or nothing is known
    values = {}
    for name, field in cls.model_fields.items():
        key = field.alias or name
        if name in bad or key not in data:
            continue
        try:
            values[name] = _adapter(cls, name).validate_python(data[key], context=context)
        except ValidationError:
            bad.add(name)
    partial = cls.model_construct(**values)
    for name in bad:
        partial.__dict__.pop(name, None)  # reading it now raises AttributeError: the check is skipped
    problems = []
    for decorator in checks:
        takes_info = len(inspect.signature(decorator.func).parameters) > 1
        try:
            decorator.func(partial, types.SimpleNamespace(context=context)) if takes_info else decorator.func(
                partial
            )
        except (AttributeError, ValidationError):
            continue  # it read an invalid field (or it already reported, all fields being valid)
        except ValueError as exc:
            problems.append(str(exc))
    return problems

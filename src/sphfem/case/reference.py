"""Generate docs/case-reference.md from the schema: ``python -m sphfem.case.reference > docs/case-reference.md``."""

from __future__ import annotations

import typing

from pydantic import BaseModel

from .schema import Case


def _type_name(annotation) -> str:
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return " \\| ".join(repr(a).replace("'", '"') for a in typing.get_args(annotation))
    if origin in (list,):
        return f"list of {_type_name(typing.get_args(annotation)[0])}"
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        return " or ".join(_type_name(a) for a in args)
    return getattr(annotation, "__name__", str(annotation))


def _model_of(annotation):
    for a in (annotation, *typing.get_args(annotation)):
        if isinstance(a, type) and issubclass(a, BaseModel):
            return a
    return None


def _default(field) -> str:
    if field.is_required():
        return "**required**"
    if field.default_factory is not None:
        return "(see section)" if _model_of(field.annotation) else "[]"
    if field.default is None:
        return "derived"
    return f"`{field.default!r}`".replace("'", '"')


def _section(model: type[BaseModel], title: str, description: str | None, optional: bool) -> list[str]:
    lines = ["", f"## {title}", ""]
    if description:
        lines += [description, ""]
    if optional:
        lines += ["Optional section.", ""]
    lines += ["| key | type | default | unit | meaning |", "|---|---|---|---|---|"]
    nested = []
    for key, sub in model.model_fields.items():
        inner = _model_of(sub.annotation)
        if inner is not None:
            nested.append((key, sub, inner))
            continue
        unit = (sub.json_schema_extra or {}).get("unit", "")
        lines.append(f"| `{key}` | {_type_name(sub.annotation)} | {_default(sub)} | {unit} | {sub.description or ''} |")
    path = title.strip("[]")
    for key, sub, inner in nested:
        table = typing.get_origin(sub.annotation) is list
        name = f"{path}.{key}"
        lines += _section(inner, f"[[{name}]]" if table else f"[{name}]", sub.description,
                          not sub.is_required() and not table)
    return lines


def render() -> str:
    lines = ["# Case file reference", "",
             "Generated from `sphfem.case.schema` (`python -m sphfem.case.reference`). Unknown keys are errors.", ""]
    top = [(n, f) for n, f in Case.model_fields.items() if _model_of(f.annotation) is None]
    lines += ["## top level", "", "| key | type | default | unit | meaning |", "|---|---|---|---|---|"]
    for name, f in top:
        unit = (f.json_schema_extra or {}).get("unit", "")
        lines.append(f"| `{name}` | {_type_name(f.annotation)} | {_default(f)} | {unit} | {f.description or ''} |")
    for name, f in Case.model_fields.items():
        model = _model_of(f.annotation)
        if model is None:
            continue
        table = typing.get_origin(f.annotation) is list
        lines += _section(model, f"[[{name}]]" if table else f"[{name}]", f.description,
                          not f.is_required() and not table)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(render(), end="")

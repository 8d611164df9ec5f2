"""Every public function, class, method and property of the package has a docstring, and every
parameter of a public function or method, and every field of a public class, is named in it (private
names, those starting with an underscore, are exempt; nothing else is).

A parameter counts as documented when its name appears as a word in the docstring, in the docstring
of the method it overrides (a task's ``evaluate`` documents its arguments once, on the base class), or
in a Typer option's ``help`` (the command line's options). A field counts as documented when the class
docstring names it, when a docstring follows it in the class body (rendered by mkdocstrings), or when
it is a pydantic field with a ``description``.

``python tests/test_docstrings.py [PREFIX]`` lists what is missing under a module prefix."""

import ast
import dataclasses
import importlib
import inspect
import pkgutil
import re
import sys
import textwrap

import wheeliekit

_VARIADIC = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)


def _public_names():
    for info in pkgutil.walk_packages(wheeliekit.__path__, "wheeliekit."):
        if info.name.endswith("__main__"):  # importing it would run the command line
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{module.__name__}.{name}", obj
            if inspect.isclass(obj):
                for member, value in vars(obj).items():
                    target = value.fget if isinstance(value, property) else getattr(value, "__func__", value)
                    if not member.startswith("_") and inspect.isfunction(target):
                        yield f"{module.__name__}.{name}.{member}", target


def _names(text: str, word: str) -> bool:
    return re.search(rf"(?<![\w.]){re.escape(word)}(?!\w)", text or "") is not None


def _inherited_docs(function) -> list[str]:
    """Docstrings of the methods a method overrides (same name on a base class)."""
    owner_name, _, member = function.__qualname__.rpartition(".")
    owner = getattr(inspect.getmodule(function), owner_name, None)
    if not inspect.isclass(owner):
        return []
    return [getattr(base, member).__doc__ or "" for base in owner.__mro__[1:] if member in vars(base)]


def _typer_help(default) -> bool:
    return bool(getattr(default, "help", None)) and type(default).__module__.startswith("typer")


def missing_parameters(function) -> list[str]:
    """Parameters of a function or method that neither its docstring nor an overridden method's names."""
    docs = [function.__doc__ or "", *_inherited_docs(function)]
    missing = []
    for parameter in inspect.signature(function).parameters.values():
        name = parameter.name
        if name in ("self", "cls") or name.startswith("_") or parameter.kind in _VARIADIC:
            continue
        if _typer_help(parameter.default) or "Context" in str(parameter.annotation):
            continue
        if not any(_names(doc, name) for doc in docs):
            missing.append(name)
    return missing


def _attribute_docstrings(cls) -> set[str]:
    """Fields of a class body followed by a string literal (an attribute docstring)."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError):
        return set()
    body = tree.body[0].body
    found = set()
    for statement, following in zip(body, body[1:]):
        if (isinstance(statement, ast.AnnAssign) and isinstance(statement.target, ast.Name)
                and isinstance(following, ast.Expr) and isinstance(following.value, ast.Constant)
                and isinstance(following.value.value, str)):
            found.add(statement.target.id)
    return found


def missing_fields(cls) -> list[str]:
    """Fields (dataclass, pydantic) or constructor parameters of a class that nothing documents."""
    if dataclasses.is_dataclass(cls):
        fields = [field.name for field in dataclasses.fields(cls) if field.init]
        described = set()
    elif hasattr(cls, "model_fields"):
        fields = list(cls.model_fields)
        described = {name for name, info in cls.model_fields.items() if info.description}
    else:
        init = vars(cls).get("__init__")
        if init is None or not inspect.isfunction(init):
            return []
        return [name for name in missing_parameters(init) if not _names(cls.__doc__, name)]
    own = [klass for klass in cls.__mro__ if klass.__module__.split(".")[0] not in ("builtins", "pydantic")]
    docs = [klass.__doc__ or "" for klass in own]
    attributes = set().union(*(_attribute_docstrings(klass) for klass in own))
    return [name for name in fields if not name.startswith("_") and name not in described
            and name not in attributes and not any(_names(doc, name) for doc in docs)]


def undocumented(prefix: str = "wheeliekit") -> list[tuple[str, list[str]]]:
    """(public name, its undocumented parameters or fields) under a module prefix."""
    out = []
    for name, obj in _public_names():
        if not name.startswith(prefix):
            continue
        missing = missing_fields(obj) if inspect.isclass(obj) else missing_parameters(obj)
        if missing:
            out.append((name, missing))
    return out


def test_every_public_name_has_a_docstring():
    names = list(_public_names())
    assert len(names) > 600
    missing = [name for name, obj in names if not (obj.__doc__ or "").strip()]
    assert not missing, f"{len(missing)} public names without a docstring: {missing[:20]}"


def test_every_parameter_and_field_is_documented():
    missing = undocumented()
    assert not missing, (f"{len(missing)} public names with undocumented parameters or fields: "
                         + "; ".join(f"{name} {fields}" for name, fields in missing[:15]))


def test_the_check_sees_an_undocumented_parameter():
    def documented(mass, stature):
        """Returns mass [kg] over stature [m]."""

    def half_documented(mass, stature):
        """Returns mass [kg] over the height."""

    @dataclasses.dataclass
    class Fields:
        """A record of ``a`` [m]."""
        a: float
        b: float
        c: float
        """c [s]."""

    assert missing_parameters(documented) == []
    assert missing_parameters(half_documented) == ["stature"]
    assert missing_fields(Fields) == ["b"]


if __name__ == "__main__":
    for name, fields in undocumented(sys.argv[1] if len(sys.argv) > 1 else "wheeliekit"):
        print(name, " ".join(fields))

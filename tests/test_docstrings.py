"""Every public function, class, method and property of the package has a docstring (private names,
those starting with an underscore, are exempt; nothing else is)."""

import importlib
import inspect
import pkgutil

import wheeliekit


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


def test_every_public_name_has_a_docstring():
    names = list(_public_names())
    assert len(names) > 600
    missing = [name for name, obj in names if not (obj.__doc__ or "").strip()]
    assert not missing, f"{len(missing)} public names without a docstring: {missing[:20]}"

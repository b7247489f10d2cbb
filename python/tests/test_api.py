"""The Python surface: keyword defaults are the command line's, docstrings are visible to help(),
the type stubs name every public method."""

import ast
import inspect
import pathlib

import pytest

import nhpid
from nhpid import _nhpid

STUBS = pathlib.Path(nhpid.__file__).with_name("_nhpid.pyi")

# Method → command whose flags it takes.
COMMANDS = {
    nhpid.System.simulate: "simulate",
    nhpid.System.certify: "certify",
    nhpid.System.critical: "critical",
    nhpid.System.sweep: "sweep",
    nhpid.generate: "generate",
}


def parse_default(text):
    """A command line default as the Python value a keyword takes."""
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return {"false": False, "true": True}.get(text, text)


@pytest.mark.parametrize("method, command", COMMANDS.items(), ids=COMMANDS.values())
def test_keyword_defaults_are_the_command_lines(method, command):
    signature = inspect.signature(method)
    params = {k: p for k, p in signature.parameters.items() if k not in ("self", "spec")}
    cli = dict(_nhpid._cli_defaults(command))
    assert set(params) == set(cli), "every flag is a keyword and every keyword a flag"
    for name, default in cli.items():
        want = None if default is None else parse_default(default)
        assert params[name].default == want, (name, params[name].default, want)


def test_docstrings_are_visible_to_help():
    for obj in (nhpid, nhpid.load, nhpid.generate, nhpid.System, nhpid.Trajectory,
                nhpid.Controller, nhpid.SpecError, nhpid.ControlError, nhpid.Report):
        assert obj.__doc__ and len(obj.__doc__) > 40, obj
    for cls in (nhpid.System, nhpid.Controller, nhpid.Trajectory):
        for name, member in vars(cls).items():
            if not name.startswith("_"):
                assert member.__doc__, f"{cls.__name__}.{name}"


def test_stubs_name_every_public_member():
    tree = ast.parse(STUBS.read_text())
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert {"load", "generate"} <= functions
    for cls in (nhpid.System, nhpid.Controller, nhpid.Trajectory):
        stubbed = set()
        for n in classes[cls.__name__].body:
            if isinstance(n, ast.FunctionDef):
                stubbed.add(n.name)
            elif isinstance(n, ast.AnnAssign):
                stubbed.add(n.target.id)
        public = {k for k in vars(cls) if not k.startswith("_")}
        assert public <= stubbed, f"{cls.__name__}: not in the stubs: {public - stubbed}"
    assert (STUBS.parent / "py.typed").exists()

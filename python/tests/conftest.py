"""Shared helpers: the checkout's root, the `nhpid` command line to compare against, and a
tolerant comparison of JSON documents."""

import json
import math
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


def cli_path() -> pathlib.Path:
    """The `nhpid` binary: $NHPID_CLI, else the newest of target/{release,debug}/nhpid."""
    if "NHPID_CLI" in os.environ:
        return pathlib.Path(os.environ["NHPID_CLI"])
    found = [p for p in (TARGET / "release" / "nhpid", TARGET / "debug" / "nhpid") if p.exists()]
    if not found:
        pytest.fail("no nhpid binary: build it (cargo build --release) or set NHPID_CLI")
    return max(found, key=lambda p: p.stat().st_mtime)


def run_cli(*args, check=True):
    """Run `nhpid ARGS...` in the checkout; returns the CompletedProcess."""
    done = subprocess.run(
        [str(cli_path()), *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "CI": "1"},
        timeout=600,
    )
    if check and done.returncode != 0:
        raise AssertionError(f"nhpid {' '.join(map(str, args))} failed:\n{done.stderr}")
    return done


def cli_json(*args, tmp_path, stdout=False):
    """Run `nhpid ARGS... --json FILE` and parse FILE (and return the printed report too with
    `stdout=True`)."""
    out = tmp_path / "out.json"
    done = run_cli(*args, "--json", out)
    doc = json.loads(out.read_text())
    return (doc, done.stdout) if stdout else doc


def assert_close(got, want, tol=1e-12, where="$"):
    """Equal documents, numbers within `tol` relative to max(1, |want|)."""
    if isinstance(want, dict):
        assert isinstance(got, dict), f"{where}: {got!r} is not a dict"
        assert list(got) == list(want), f"{where}: keys {list(got)} != {list(want)}"
        for k in want:
            assert_close(got[k], want[k], tol, f"{where}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, (list, tuple)), f"{where}: {got!r} is not a list"
        assert len(got) == len(want), f"{where}: length {len(got)} != {len(want)}"
        for i, (g, w) in enumerate(zip(got, want)):
            assert_close(g, w, tol, f"{where}[{i}]")
    elif isinstance(want, float) or (isinstance(want, int) and isinstance(got, float)):
        if math.isnan(want):
            assert math.isnan(got), f"{where}: {got} is not NaN"
        else:
            assert abs(got - want) <= tol * max(1.0, abs(want)), f"{where}: {got} != {want}"
    else:
        assert got == want, f"{where}: {got!r} != {want!r}"


def spec(name: str) -> str:
    """The path of a shipped spec, relative to the checkout (as the CLI is run from there)."""
    return str(ROOT / "specs" / name)

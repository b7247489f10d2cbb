"""The extension built alone (maturin builds `-p nhpid-python`) resolves the features `cargo test
--workspace` resolves, in every crate they share: otherwise CI's Python build would rebuild
those crates and every nhpid crate above them instead of reusing the test build's artifacts
(python/Cargo.toml's feature pins, `.ci/run`)."""

import collections
import re
import shutil
import subprocess

import pytest

from conftest import ROOT


def features(*args):
    """{package: its enabled features} as `cargo tree` resolves them."""
    out = subprocess.run(
        ["cargo", "tree", "--offline", *args, "-f", "{p}|{f}", "--prefix", "none"],
        cwd=ROOT, capture_output=True, text=True, check=True, timeout=300,
    ).stdout
    found = collections.defaultdict(set)
    for line in out.splitlines():
        package, _, enabled = line.replace(" (*)", "").replace(" (proc-macro)", "").partition("|")
        package = re.sub(r" \(/[^)]*\)", "", package).strip()
        found[package] |= {f for f in enabled.split(",") if f}
    return found


@pytest.mark.skipif(shutil.which("cargo") is None, reason="needs cargo")
def test_the_extension_alone_resolves_the_workspaces_features():
    workspace = features("--workspace")
    alone = features("-p", "nhpid-python", "-e", "normal,build")
    differ = {
        p: sorted(workspace[p] ^ alone[p]) for p in alone if p in workspace and alone[p] != workspace[p]
    }
    assert not differ, f"pin these features in python/Cargo.toml: {differ}"

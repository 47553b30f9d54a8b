"""The examples of docs/ECOSYSTEM.md run as written (each skipped only when a library it imports is missing)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parent.parent / "docs" / "ECOSYSTEM.md"
BLOCKS = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)


def test_the_document_has_an_example_per_integration():
    expected = ("nnftsmc.integrations.rotorpy", "nnftsmc.integrations.gym", "TrackingVectorEnv", "nnftsmc.integrations.dask",
                "export.write")
    assert len(BLOCKS) == len(expected)
    for block, name in zip(BLOCKS, expected):
        assert name in block


@pytest.mark.parametrize("code", BLOCKS, ids=[f"example{i + 1}" for i in range(len(BLOCKS))])
def test_example_runs(code, tmp_path, monkeypatch, capsys):
    for node in ast.walk(ast.parse(code)):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        for name in names:
            top = name.split(".")[0]
            if top != "nnftsmc":
                pytest.importorskip(top if top != "dask" else "dask.distributed", reason=f"{top} is not installed")
    monkeypatch.chdir(tmp_path)  # the examples write files
    exec(compile(code, str(DOC), "exec"), {"__name__": "__main__"})  # as a script would
    assert capsys.readouterr().out.strip()  # every example prints its result

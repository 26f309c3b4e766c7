"""Every notebooks/*.md (the source) has an .ipynb pair with the same cells, and vice versa."""

from pathlib import Path

import jupytext
import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(NOTEBOOKS.glob("*.md"))


def cells(nb) -> list[tuple[str, str, list[str]]]:
    return [(c.cell_type, c.source.strip(), sorted(c.metadata.get("tags", []))) for c in nb.cells]


def test_every_ipynb_has_a_source():
    assert {p.stem for p in NOTEBOOKS.glob("*.ipynb")} == {p.stem for p in SOURCES}


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.name)
def test_pair_in_sync_and_executed(source: Path):
    paired = source.with_suffix(".ipynb")
    assert paired.exists(), f"{paired.name} missing: run `make sync`"
    text, ipynb = jupytext.read(source), nbformat.read(paired, as_version=4)
    assert cells(text) == cells(ipynb), f"{paired.name} is out of sync with {source.name}"
    code = [c for c in ipynb.cells if c.cell_type == "code"]
    assert all(c.execution_count for c in code), f"{paired.name} has unexecuted cells"

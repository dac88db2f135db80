"""The mutation check's planted bugs still apply to the code (docs/testing.md): each edit's text
occurs exactly once in its file, so a refactor that moves a line cannot turn a mutation into one
that plants nothing and reads as caught."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
from mutation_check import MUTATIONS  # noqa: E402


@pytest.mark.parametrize("mutation", MUTATIONS, ids=[m.name for m in MUTATIONS])
def test_every_mutation_plants_its_bug_once(mutation):
    for file, old, new in mutation.edits:
        assert (ROOT / file).read_text().count(old) == 1, (file, old)
        assert old != new


def test_the_table_in_the_docs_lists_every_mutation():
    text = (ROOT / "docs" / "testing.md").read_text()
    assert [m.name for m in MUTATIONS if f"(`{m.name}`)" not in text] == []

"""The parameter table of docs/parameters.md is the one the code declares (kept true as the defaults change)."""
from pathlib import Path

from sphcore.config import describe_defaults


def test_parameter_table_matches_defaults():
    table = (Path(__file__).resolve().parents[1] / "docs" / "parameters.md").read_text()
    assert describe_defaults() in table, "regenerate the table with `python -m sphcore params`"

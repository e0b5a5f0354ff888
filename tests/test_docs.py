"""The README's parameter table is the one the code declares (kept true as the defaults change)."""
from pathlib import Path

from sphcore.config import describe_defaults


def test_readme_parameter_table_matches_defaults():
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert describe_defaults() in readme, "regenerate the table with `python -m sphcore params`"

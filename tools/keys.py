"""Rewrite the key reference of docs/files.md from the schema (driveby.io's types and
KEY_DOCS). tests/test_grammar.py checks that the file holds what this writes."""

from pathlib import Path

from driveby.app.grammar import key_reference

PAGE = Path(__file__).resolve().parents[1] / "docs" / "files.md"
BEGIN, END = "<!-- keys: begin -->\n", "<!-- keys: end -->"


def main() -> None:
    text = PAGE.read_text()
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    PAGE.write_text(head + BEGIN + key_reference() + END + tail)


if __name__ == "__main__":
    main()

"""mkdocs hook: docs/files.md's key reference, made from the schema when the site is built
(driveby.app.grammar.key_reference; `driveby keys` prints the same table)."""

MARKER = "<!-- key reference -->"


def on_page_markdown(markdown, page, config, files):
    if MARKER not in markdown:
        return markdown
    from driveby.app.grammar import key_reference

    return markdown.replace(MARKER, key_reference())

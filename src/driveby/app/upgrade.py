"""`driveby upgrade`'s text rewrite: a 0.1 file's lines in the one grammar with its
comments kept (`upgrade_text`). Used where the result parses to exactly the tables of the
dict rewrite (`driveby.app.grammar.upgrade`); otherwise the command prints that one."""

from __future__ import annotations

import re

from .grammar import GRID_PATHS, RUN_HOME

__all__ = ["upgrade_text"]

#: A 0.1 grid key (a row's label) -> its path.
_PATH_OF = {label: path for path, label in GRID_PATHS.items()}
_HEADER = re.compile(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r'^(\s*)("?)([\w.]+)("?)(\s*=\s*)(.*)$')


def _blocks(lines: list[str]) -> tuple[list[str], list[tuple[str, list[str]]]]:
    """(the lines before the first table, [(table name, its lines incl. the header)])."""
    head: list[str] = []
    blocks: list[tuple[str, list[str]]] = []
    for line in lines:
        m = _HEADER.match(line)
        if m and not line.lstrip().startswith("#"):
            blocks.append((m.group(1), [line]))
        elif blocks:
            blocks[-1][1].append(line)
        else:
            head.append(line)
    return head, blocks


def _entries(lines: list[str]) -> list[tuple[str | None, list[str]]]:
    """A block's body as (key or None for a comment/blank, its lines: a value may go on over
    several lines while its brackets are open)."""
    out: list[tuple[str | None, list[str]]] = []
    depth = 0
    for line in lines:
        if depth > 0:
            out[-1][1].append(line)
        else:
            m = _KEY.match(line)
            out.append((m.group(3) if m and not line.lstrip().startswith("#") else None, [line]))
        code = line.split("#", 1)[0]
        depth += code.count("[") + code.count("{") - code.count("]") - code.count("}")
    return out


def _rename(line: str, new: str) -> str:
    m = _KEY.match(line)
    return f'{m.group(1)}"{new}"{m.group(5)}{m.group(6)}' if m else line


def upgrade_text(text: str, kind: str) -> str | None:
    """The file's text in the one grammar, comments kept, or None where it holds what the
    text rewrite does not (several vehicle models: the dict rewrite prints them)."""
    head, blocks = _blocks(text.splitlines())
    names = [b for b, _ in blocks]
    if kind == "sweep":
        if any(n.startswith("models") for n in names):
            return None
        moved: dict[str, list[str]] = {}
        out_blocks: list[tuple[str, list[str]]] = []
        for name, lines in blocks:
            header, body = lines[0], lines[1:]
            if name == "vehicle":
                out_blocks.append(("vehicles", [header.replace("[vehicle]", "[[vehicles]]", 1),
                                                *body]))
            elif name == "run":
                for key, entry in _entries(body):
                    if key is None:
                        continue
                    moved.setdefault(RUN_HOME[key], []).extend(entry)
            elif name == "grid":
                new = []
                for key, entry in _entries(body):
                    if key in _PATH_OF:
                        entry = [_rename(entry[0], _PATH_OF[key]), *entry[1:]]
                    elif key is not None and key.startswith("vehicle."):
                        entry = [_rename(entry[0], "vehicles.0." + key[8:]), *entry[1:]]
                    new.extend(entry)
                out_blocks.append((name, [header, *new]))
            else:
                out_blocks.append((name, lines))
        for table, entries in moved.items():  # into the table, or a new one before [grid]
            at = next((i for i, (n, _) in enumerate(out_blocks) if n == table), None)
            if at is None:
                at = next((i for i, (n, _) in enumerate(out_blocks) if n == "grid"),
                          len(out_blocks))
                out_blocks.insert(at, (table, [f"[{table}]", *entries, ""]))
            else:
                lines = out_blocks[at][1]
                while lines and not lines[-1].strip():  # before the block's trailing blanks
                    lines.pop()
                out_blocks[at] = (table, [*lines, *entries, ""])
        blocks = out_blocks
    else:  # a campaign
        ident: list[str] = []
        out_blocks = []
        for name, lines in blocks:
            header, body = lines[0], lines[1:]
            if name == "campaign":
                keep: list[str] = []
                for key, entry in _entries(body):
                    (ident if key in ("method", "spacing") else keep).extend(entry)
                out_blocks.append((name, [header, *keep]))
            elif name == "traffic" and not header.lstrip().startswith("[["):
                out_blocks.append(("traffic_stream",
                                   [header.replace("[traffic]", "[traffic_stream]", 1), *body]))
            elif name == "grid":
                new = []
                for key, entry in _entries(body):
                    table, _, rest = (key or "").partition(".")
                    if table == "vehicles" and rest and not rest.split(".")[0].isdigit():
                        entry = [_rename(entry[0], f"vehicles.0.{rest}"), *entry[1:]]
                    elif table == "traffic" and rest:
                        entry = [_rename(entry[0], f"traffic_stream.{rest}"), *entry[1:]]
                    elif key in ("campaign.method", "campaign.spacing"):
                        entry = [_rename(entry[0], f"identification.{rest}"), *entry[1:]]
                    new.extend(entry)
                out_blocks.append((name, [header, *new]))
            else:
                out_blocks.append((name, lines))
        if ident:
            at = next((i + 1 for i, (n, _) in enumerate(out_blocks) if n == "campaign"),
                      len(out_blocks))
            out_blocks.insert(at, ("identification", ["[identification]", *ident, ""]))
        blocks = out_blocks
    lines = [*head, *(line for _, block in blocks for line in block)]
    return "\n".join(lines).rstrip("\n") + "\n"

"""Reading a case file's text: the size caps, TOML syntax errors with their
line, and the line of every key (a small scanner beside :mod:`tomllib`, which
gives no positions)."""

from __future__ import annotations

import re
from typing import Any

from ..errors import InvalidInputError
from .schema import _located

#: The largest case file read, bytes: a case is a few kB; a command of 30,001
#: samples written out is under 1 MB.
MAX_CASE_FILE_BYTES = 4 * 2**20

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]


#: The most parts a dotted key may have. The schema's deepest key has 2;
#: tomllib's time grows with the square of a key's parts (20,000 take 12 s).
MAX_KEY_PARTS = 16


def _check_size(text: str, source: str) -> None:
    """Refuse, before parsing, a text over the size cap or a key of too many parts."""
    if len(text.encode("utf-8", "surrogatepass")) > MAX_CASE_FILE_BYTES:
        raise _located(
            InvalidInputError(
                f"{source}: case file is larger than {MAX_CASE_FILE_BYTES // 2**20} MiB"
            ),
            source,
            None,
            None,
        )
    for number, line in enumerate(text.splitlines(), start=1):
        head = line.lstrip()
        key = head[: head.find("]")] if head.startswith("[") else head.split("=", 1)[0]
        if key.count(".") >= MAX_KEY_PARTS:
            raise _located(
                InvalidInputError(
                    f"{source}:{number}: a key has {key.count('.') + 1} dotted parts, more "
                    f"than {MAX_KEY_PARTS}"
                ),
                source,
                number,
                None,
            )


def _syntax_error(source: str, exc: Exception) -> InvalidInputError:
    msg = str(exc)
    m = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*\Z", msg)
    if m:
        return _located(
            InvalidInputError(
                f"{source}:{m.group(1)}:{m.group(2)}: TOML syntax "
                f"error: {msg[: m.start()]} (line {m.group(1)}, "
                f"column {m.group(2)})"
            ),
            source,
            int(m.group(1)),
            None,
        )
    return _located(InvalidInputError(f"{source}: TOML syntax error: {msg}"), source, None, None)


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _skip_blank(text: str, i: int) -> int:
    while i < len(text) and text[i] in " \t":
        i += 1
    return i


def _parse_key(text: str, i: int) -> tuple[list[str], int]:
    """A (dotted) key starting at ``i``: its parts and the index after it."""
    parts: list[str] = []
    while True:
        i = _skip_blank(text, i)
        c = text[i]
        if c == '"':
            j = i + 1
            while text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            parts.append(tomllib.loads(f"k = {text[i : j + 1]}")["k"])
            i = j + 1
        elif c == "'":
            j = text.index("'", i + 1)
            parts.append(text[i + 1 : j])
            i = j + 1
        else:
            m = _BARE_KEY.match(text, i)
            if m is None:
                raise ValueError(f"no key at offset {i}")
            parts.append(m.group())
            i = m.end()
        i = _skip_blank(text, i)
        if i < len(text) and text[i] == ".":
            i += 1
            continue
        return parts, i


def _skip_string(text: str, i: int) -> int:
    """Index just after the string starting at ``i``."""
    for quote, escapes in (('"""', True), ("'''", False)):
        if text.startswith(quote, i):
            j = i + 3
            while not text.startswith(quote, j):
                j += 2 if (escapes and text[j] == "\\") else 1
            j += 3
            while j < len(text) and text[j] == quote[0]:  # up to two quotes before the end
                j += 1
            return j
    quote = text[i]
    j = i + 1
    while text[j] != quote:
        j += 2 if (quote == '"' and text[j] == "\\") else 1
    return j + 1


def _key_lines(text: str) -> dict[tuple[str, ...], int]:
    """Line (1-based) of every table header and key in valid TOML ``text``.

    Keys are paths, e.g. ``("controller", "Gamma_x")``; a table's line is
    that of its header, or of the first dotted key that creates it. Keys
    inside inline tables are recorded too; array elements are not.
    """
    lines: dict[tuple[str, ...], int] = {}
    try:
        _scan(text, lines)
    except (ValueError, IndexError):  # pragma: no cover - only on text tomllib rejects
        pass
    return lines


def _scan(text: str, lines: dict[tuple[str, ...], int]) -> None:
    table: tuple[str, ...] = ()
    stack: list[tuple[str, tuple[str, ...]]] = []  # open '[' / '{' with the key assigned
    last_key: tuple[str, ...] = ()
    expect_key = True
    line, i, n = 1, 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
            if not stack:
                expect_key = True
            continue
        if c in " \t\r":
            i += 1
            continue
        if c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        if expect_key:
            expect_key = False
            if stack and stack[-1][0] == "{" and c == "}":
                stack.pop()
                i += 1
                continue
            if not stack and c == "[":
                double = text.startswith("[[", i)
                parts, i = _parse_key(text, i + (2 if double else 1))
                table = tuple(parts)
                lines.setdefault(table, line)
                i = text.index("]", i) + (2 if double else 1)
                continue
            base = stack[-1][1] if stack else table
            parts, i = _parse_key(text, i)
            last_key = base + tuple(parts)
            for k in range(len(base) + 1, len(last_key) + 1):
                lines.setdefault(last_key[:k], line)
            i = _skip_blank(text, i) + 1  # past '='
            continue
        if c in "\"'":
            j = _skip_string(text, i)
            line += text.count("\n", i, j)
            i = j
            continue
        if c == "[":
            stack.append(("[", last_key))
        elif c == "{":
            stack.append(("{", last_key))
            expect_key = True
        elif c in "]}":
            stack.pop()
        elif c == "," and stack and stack[-1][0] == "{":
            expect_key = True
        i += 1


def parse(text: str, source: str) -> tuple[dict[str, Any], dict[tuple[str, ...], int]]:
    """The document of a case file's text and the line of each key, after the
    size caps; a syntax error names the file and line."""
    _check_size(text, source)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _syntax_error(source, exc) from None
    return doc, _key_lines(text)

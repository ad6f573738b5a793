"""A tool path's source, given the same way to every reader: a file, or the text itself.

:func:`source_text` takes a :class:`~pathlib.Path` (a file), or a ``str`` that names an existing
file, or a ``str`` that is the document itself (it holds a line break, or, for markup, starts with
``<``); anything else is refused with what was looked for.
"""

from __future__ import annotations

from pathlib import Path

from pathctl.exceptions import InvalidParameterError
from pathctl.files import MAX_INPUT_BYTES, check_input_size


def source_text(source: str | Path, what: str) -> tuple[str, str]:
    """(the text, a name for messages) of ``source``; ``what`` names the kind ("G-code",
    "SVG") in the errors."""
    if isinstance(source, Path) or (
        isinstance(source, str) and "\n" not in source and not source.lstrip().startswith("<")
    ):
        path = Path(source)
        if not path.is_file():
            raise InvalidParameterError(
                f"no {what} file at {path} (give a file, or the {what} text itself)"
            )
        check_input_size(path, f"the {what} file")
        try:
            return path.read_text(), path.name
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidParameterError(f"cannot read the {what} file {path}: {exc}") from exc
    if not isinstance(source, str):
        raise InvalidParameterError(
            f"a {what} source is a file (a path) or its text (a str), got {type(source).__name__}"
        )
    if len(source) > MAX_INPUT_BYTES:
        raise InvalidParameterError(
            f"the {what} text is {len(source) / 2**20:.1f} MiB, past the"
            f" {MAX_INPUT_BYTES / 2**20:.0f} MiB pathctl reads"
        )
    return source, f"the {what} text"

"""Text from a user (a policy name, a path, the labels of a compared summary) escaped
where the harness prints it (docs/harness.md, Guarantees): on a verdict line, as one
line with no control character, so that a newline in a name cannot forge a ``PASS``
line or start a GitHub workflow command; in a workflow command, as GitHub's runner
expects (``%25``, ``%0D``, ``%0A``)."""

from __future__ import annotations

import re

#: What could break a line or a terminal, or not print at all: C0 controls, DEL, C1
#: controls, the Unicode line and paragraph separators, and lone surrogates (the bytes
#: of a file name that are not UTF-8, decoded with ``surrogateescape``).
_UNPRINTABLE = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029\ud800-\udfff]")


def printable(s: str) -> str:
    """`s` with each unprintable character written as Python writes it in a string
    literal (``\\n``, ``\\x1b``, ``\\u2028``, ``\\udcff``); other text unchanged."""
    return _UNPRINTABLE.sub(lambda m: repr(m.group())[1:-1], s)


def workflow_data(s: str) -> str:
    """`s` as the data of a GitHub workflow command (after ``::``)."""
    return s.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def workflow_property(s: str) -> str:
    """`s` as a property value of a GitHub workflow command (``title=``)."""
    return workflow_data(s).replace(":", "%3A").replace(",", "%2C")

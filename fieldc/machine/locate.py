"""Where a key of a checked machine was written: file:line:col for messages of later
stages (the field of view, the scanner's range, the memory a build needs), which find
problems in a `Machine` that no longer carries YAML marks."""

from __future__ import annotations

import re

from fieldc.machine.model import Machine
from fieldc.machine.yamlmarks import Marked, load_marked

_STEP = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def locate(machine: Machine, key: str) -> str:
    """ "path:line:col" of key (e.g. "scanner.fov", "arm.joints[1].range") in the machine's
    source text; the nearest written parent when the key was left to its default, the
    path alone when the text is not at hand."""
    where = machine.source_path or "machine"
    if not machine.source_text:
        return where
    try:
        root, _ = load_marked(machine.source_text, where)
    except Exception:  # the text was checked once; a failure here only loses the line
        return where
    node: Marked | None = root
    found = root
    for name, index in _STEP.findall(key):
        if node is None:
            break
        if name and node.is_mapping:
            node = node.value.get(name)
        elif index and node.is_sequence and int(index) < len(node.value):
            node = node.value[int(index)]
        else:
            node = None
        if node is not None:
            found = node
    if found is None:
        return where
    return f"{where}:{found.line}:{found.col}"


def locate_message(machine: Machine, message: str) -> str:
    """A later stage's message "[path: ]key.path: what" with the key's line and column:
    "path:line:col: key.path: what". Messages without a known key come back unchanged."""
    from fieldc.machine.schema import SPECS

    text = message
    prefix = f"{machine.source_path}: "
    if machine.source_path and text.startswith(prefix):
        text = text[len(prefix) :]
    head, sep, rest = text.partition(": ")
    if not sep or re.sub(r"\[\d+\]", "[]", head) not in SPECS:
        return message
    return f"{locate(machine, head)}: {head}: {rest}"

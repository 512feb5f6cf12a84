"""YAML with locations: every mapping, sequence and scalar keeps where it was written.

`load_marked(text, path)` parses one YAML document safely (plain data only: mappings,
lists, strings, numbers, booleans, null) into a tree of `Marked` values. Problems that the
YAML itself has (syntax, tags that would construct objects, duplicate keys, non-text
keys, recursive aliases) are collected as `Problem` rows; a syntax error ends parsing and
is raised at once as `InputError`, the others are returned with the tree (the refused
nodes marked `bad`) so that the checker can report everything together.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import yaml

from fieldc.errors import InputError, Problem

_TAG = "tag:yaml.org,2002:"
# Scalars SafeConstructor builds as plain values; everything else is refused.
_SCALAR_TAGS = frozenset(
    _TAG + t for t in ("null", "bool", "int", "float", "str", "timestamp", "binary")
)
# Implicit tags of plain scalars that SafeConstructor would not build: read as text.
_TEXT_TAGS = frozenset((_TAG + "value", _TAG + "merge"))
_MAP_TAG = _TAG + "map"
_SEQ_TAG = _TAG + "seq"
_MERGE_TAG = _TAG + "merge"
# YAML 1.1 (PyYAML) reads 1e-3 and 1.0e3 as text; YAML 1.2 and users read them as numbers.
_FLOAT_EXP = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
_LINE_BREAKS = re.compile(r"\r\n|[\n\r\x85\u2028\u2029]")


@dataclass(frozen=True, eq=False)
class Marked:
    """A YAML value and where it was written.

    value: dict[str, Marked] for a mapping (file order), list[Marked] for a sequence, or a
      scalar's Python value (str, int, float, bool, None, and rarer date or bytes).
    line, col: 1-based position of the node's first character.
    text: a scalar's source text as written ("" for collections and empty values).
    keys: for a mapping, each key as its own Marked (for messages about a key).
    bad: the node was refused and already reported; checkers skip it silently.
    """

    value: Any
    line: int
    col: int
    text: str = ""
    keys: dict[str, Marked] = field(default_factory=dict)
    bad: bool = False

    @property
    def is_mapping(self) -> bool:
        return isinstance(self.value, dict) and not self.bad

    @property
    def is_sequence(self) -> bool:
        return isinstance(self.value, list) and not self.bad


class MarkedLoader(yaml.SafeLoader):
    """A SafeLoader that builds `Marked` trees instead of plain Python data."""

    def __init__(self, text: str, path: str):
        super().__init__(text)
        self.path = path
        self.problems: list[Problem] = []
        self._done: dict[int, Marked] = {}
        self._busy: set[int] = set()

    def load_marked(self) -> Marked | None:
        """The document's root, or None for a stream without a document."""
        node = self.get_single_node()
        return None if node is None else self._marked(node, "")

    def _problem(self, node: yaml.Node, key: str, message: str) -> None:
        mark = node.start_mark
        self.problems.append(Problem(self.path, mark.line + 1, mark.column + 1, key, message))

    def _refuse(self, node: yaml.Node, key: str, message: str) -> Marked:
        self._problem(node, key, message)
        return _at(node, None, bad=True)

    def _marked(self, node: yaml.Node, key: str) -> Marked:
        # Aliases share nodes: build each node once (no exponential blow-up), and refuse
        # an alias that points into its own value (a cycle).
        done = self._done.get(id(node))
        if done is not None:
            return done
        if id(node) in self._busy:
            return self._refuse(node, key, "an alias refers to the value that contains it")
        self._busy.add(id(node))
        try:
            marked = self._build(node, key)
        finally:
            self._busy.discard(id(node))
        self._done[id(node)] = marked
        return marked

    def _build(self, node: yaml.Node, key: str) -> Marked:
        if isinstance(node, yaml.ScalarNode):
            return self._scalar(node, key)
        if isinstance(node, yaml.SequenceNode):
            if node.tag != _SEQ_TAG:
                return self._refuse(node, key, _tag_message(node.tag))
            items = [self._marked(item, f"{key}[{i}]") for i, item in enumerate(node.value)]
            return _at(node, items)
        if isinstance(node, yaml.MappingNode):
            if node.tag != _MAP_TAG:
                return self._refuse(node, key, _tag_message(node.tag))
            return self._mapping(node, key)
        raise TypeError(f"unexpected YAML node {node!r}")  # pragma: no cover (a bug)

    def _scalar(self, node: yaml.ScalarNode, key: str) -> Marked:
        tag = node.tag
        if tag in _TEXT_TAGS:
            return _at(node, node.value, text=node.value)
        if tag not in _SCALAR_TAGS:
            return self._refuse(node, key, _tag_message(tag))
        try:
            value = self.construct_object(node)
        except (ValueError, TypeError, KeyError, AttributeError, yaml.YAMLError):
            # the YAML text does not fit its tag, e.g. "!!int abc"
            text = node.value if len(node.value) <= 40 else node.value[:37] + "..."
            return self._refuse(node, key, f"{text!r} cannot be read as {_short_tag(tag)}")
        why = _ambiguous_number(tag, node.value, value)
        if why:
            return self._refuse(node, key, why)
        return _at(node, value, text=node.value)

    def _key(self, node: yaml.Node, key: str) -> str | None:
        if isinstance(node, yaml.ScalarNode) and (
            node.tag in _SCALAR_TAGS or node.tag in _TEXT_TAGS
        ):
            return node.value
        if isinstance(node, yaml.ScalarNode):
            self._problem(node, key, _tag_message(node.tag))
        else:
            self._problem(node, key, "a key must be a plain name, got a list or mapping")
        return None

    def _mapping(self, node: yaml.MappingNode, key: str) -> Marked:
        values: dict[str, Marked] = {}
        keys: dict[str, Marked] = {}
        merges: list[yaml.Node] = []
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG and isinstance(key_node, yaml.ScalarNode):
                merges.append(value_node)
                continue
            name = self._key(key_node, key)
            if name is None:
                continue
            path = f"{key}.{name}" if key else name
            if name in keys:
                first = keys[name]
                self._problem(key_node, path, f"duplicate key (first at {first.line}:{first.col})")
                continue
            keys[name] = _at(key_node, name, text=name)
            values[name] = self._marked(value_node, path)
        # Merge keys ("<<: *defaults"): explicit keys win, then earlier merged mappings.
        for merge in merges:
            sources = merge.value if isinstance(merge, yaml.SequenceNode) else [merge]
            for source in sources:
                if not isinstance(source, yaml.MappingNode):
                    self._problem(source, key, "'<<' merges a mapping or a list of mappings")
                    continue
                merged = self._marked(source, key)
                if not merged.is_mapping:
                    continue
                for name, value in merged.value.items():
                    if name not in values:
                        keys[name] = merged.keys[name]
                        values[name] = value
        return _at(node, values, keys=keys)


MarkedLoader.add_implicit_resolver(_TAG + "float", _FLOAT_EXP, list("-+0123456789."))


def _at(node: yaml.Node, value: Any, *, text: str = "", **kw: Any) -> Marked:
    mark = node.start_mark
    return Marked(value, mark.line + 1, mark.column + 1, text=text, **kw)


_LEADING_ZERO = re.compile(r"[-+]?0[0-9_]+")
_BASE_PREFIX = re.compile(r"[-+]?0[xXbBoO]")


def _ambiguous_number(tag: str, text: str, value: Any) -> str:
    """Why a YAML 1.1 number is read otherwise than a reader of the file expects, or ""
    (a leading zero is octal, '_' is dropped, 0x/0b are other bases, a:b is base 60)."""
    if tag not in (_TAG + "int", _TAG + "float"):
        return ""
    shown = text if len(text) <= 40 else text[:37] + "..."
    if ":" in text:
        return (
            f"'{shown}' is a base-60 number in YAML 1.1 (read as {value}), not a time or a "
            "pair; write the plain decimal number"
        )
    if tag == _TAG + "int" and _BASE_PREFIX.match(text):
        return f"'{shown}' is in another base (read as {value}); write the plain decimal number"
    if tag == _TAG + "int" and _LEADING_ZERO.fullmatch(text):
        return (
            f"'{shown}' has a leading zero, which YAML 1.1 reads as octal ({value}), not "
            f"{int(text.replace('_', ''), 10)}; write the number without leading zeros"
        )
    if "_" in text:
        return (
            f"'{shown}' has '_' in it, which YAML 1.1 drops (read as {value}); write the "
            "number without '_'"
        )
    return ""


def _short_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG) :] if tag.startswith(_TAG) else tag


def _tag_message(tag: str) -> str:
    return (
        f"the tag {_short_tag(tag)} is not allowed: a machine description is plain data "
        "(mappings, lists, text, numbers, true/false, null)"
    )


def line_col(text: str, index: int) -> tuple[int, int]:
    """1-based line and column of text[index], counting line breaks as YAML does."""
    before = text[:index]
    breaks = list(_LINE_BREAKS.finditer(before))
    if not breaks:
        return 1, index + 1
    return len(breaks) + 1, index - breaks[-1].end() + 1


def _syntax_problem(exc: yaml.YAMLError, text: str, path: str) -> Problem:
    if isinstance(exc, yaml.reader.ReaderError):
        line, col = line_col(text, exc.position)
        return Problem(
            path,
            line,
            col,
            "",
            f"character #x{exc.character:04x} is not allowed in YAML",
        )
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        message = exc.problem or exc.context or "not valid YAML"
        if exc.context and exc.problem and exc.problem.startswith("but "):
            message = f"{exc.context}, {exc.problem}"
        elif exc.context and exc.context_mark is not None and exc.problem_mark is not None:
            cm = exc.context_mark
            message += f" ({exc.context} at {cm.line + 1}:{cm.column + 1})"
        if "'\\t'" in message:
            message += "; YAML indents with spaces, not tabs"
        elif message.startswith("expected <block end>"):
            message += "; check the indentation"
        if mark is None:
            return Problem(path, None, None, "", message)
        return Problem(path, mark.line + 1, mark.column + 1, "", message)
    return Problem(path, None, None, "", f"not valid YAML: {exc}")  # pragma: no cover


def load_marked(text: str, path: str) -> tuple[Marked | None, list[Problem]]:
    """Parse text (one YAML document) into a Marked tree and the problems found.

    Returns (None, []) for a stream without a document (empty, or only comments).
    Raises InputError for syntax errors, which leave no tree to check.
    """
    try:
        loader = MarkedLoader(text, path)
        try:
            root = loader.load_marked()
        finally:
            loader.dispose()
    except yaml.YAMLError as exc:
        raise InputError(_syntax_problem(exc, text, path)) from None
    except RecursionError:
        raise InputError(
            Problem(path, None, None, "", "the YAML nests too deeply to be a machine description")
        ) from None
    return root, loader.problems

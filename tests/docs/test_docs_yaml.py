"""Every YAML block of the docs and the README is loaded by the real loader
(fieldc.machine.check_machine_text), as one of:

- a whole machine file (no marker): it must load;
- `<!-- fieldc:yaml-fragment -->` above it: a piece of a machine file; merged into
  machines/paper-3link.yaml (mappings merged, anything else replaced), it must load;
- `<!-- fieldc:yaml-search -->` above it: a search file of `fieldc mounts` (a `mounts:`
  section); it must pass the search checker (fieldc.mounts.space.check_search_text);
- `<!-- fieldc:yaml-error FILE -->` above it: an error example; loading it as FILE must
  fail, and every problem the loader reports must appear, as the loader words it, in the
  next code block of the page (the message shown beside it).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from docspages import ROOT, page_paths, shown

from docsgen.markdown import Block, read_page
from fieldc.errors import InputError
from fieldc.machine import check_machine_text

BASE = ROOT / "machines" / "paper-3link.yaml"
KINDS = (None, "yaml-fragment", "yaml-error", "yaml-search")


def yaml_blocks() -> list[tuple[Block, Block | None]]:
    """Every YAML block with the block after it on its page (None if last)."""
    found = []
    for path in page_paths():
        blocks = read_page(path).blocks
        for k, block in enumerate(blocks):
            if block.language in ("yaml", "yml"):
                found.append((block, blocks[k + 1] if k + 1 < len(blocks) else None))
    return found


def merged(base: object, piece: object) -> object:
    if isinstance(base, dict) and isinstance(piece, dict):
        out = dict(base)
        for key, value in piece.items():
            out[key] = merged(base.get(key), value) if key in base else value
        return out
    return piece


def load_fragment(text: str, folder: Path) -> None:
    """Load text merged into the base machine, in folder (where a workload it names is
    made: the loader checks that the file exists)."""
    piece = yaml.safe_load(text)
    assert isinstance(piece, dict), "a fragment is a mapping of machine-file sections"
    machine = merged(yaml.safe_load(BASE.read_text()), piece)
    workload = (machine.get("clustering") or {}).get("workload")  # type: ignore[union-attr]
    if isinstance(workload, str):
        names = [j["name"] for j in machine["arm"]["joints"]]  # type: ignore[index]
        (folder / workload).write_text(",".join(names) + "\n")
    check_machine_text(yaml.safe_dump(machine, sort_keys=False), str(folder / "machine.yaml"))


def check_block(block: Block, after: Block | None, folder: Path) -> None:
    kind, args = block.marker if block.marker else (None, "")
    if kind not in KINDS:
        raise AssertionError(f"{block.where}: unknown marker fieldc:{kind} above a YAML block")
    if kind is None:
        check_machine_text(block.text, block.where)
    elif kind == "yaml-fragment":
        load_fragment(block.text, folder)
    elif kind == "yaml-search":
        from fieldc.mounts.space import check_search_text

        check_search_text(block.text, block.where)
    else:
        assert args, f"{block.where}: yaml-error names the file its message shows"
        with pytest.raises(InputError) as exc:
            check_machine_text(block.text, args)
        assert after is not None, f"{block.where}: an error example needs its message after it"
        for problem in exc.value.problems:
            assert str(problem) in after.text, (
                f"{block.where}: the loader says\n  {problem}\nwhich the message at "
                f"{after.where} does not show"
            )


def test_every_yaml_block_loads_or_fails_as_shown(tmp_path):
    blocks = yaml_blocks()
    assert len(blocks) >= 6, f"only {len(blocks)} YAML blocks found: is the scan broken?"
    failures = []
    for k, (block, after) in enumerate(blocks):
        folder = tmp_path / str(k)
        folder.mkdir()
        try:
            check_block(block, after, folder)
        except InputError as exc:
            failures.append(f"{shown(block.path)}:{block.line}: does not load:\n{exc}")
        except AssertionError as exc:
            failures.append(str(exc))
    assert not failures, "\n\n".join(failures)


def _page(tmp_path: Path, text: str) -> list[tuple[Block, Block | None]]:
    path = tmp_path / "page.md"
    path.write_text(text)
    blocks = read_page(path).blocks
    return [(b, blocks[k + 1] if k + 1 < len(blocks) else None) for k, b in enumerate(blocks)]


WHOLE = "```yaml\nname: x\narm:\n  joints: []\nscanner: {model: LMS111, position: [0, 1]}\n```\n"


def test_a_machine_that_does_not_load_fails(tmp_path):
    ((block, after),) = _page(tmp_path, WHOLE)
    with pytest.raises(InputError, match="expected a non-empty list of joints"):
        check_block(block, after, tmp_path)


def test_a_fragment_with_a_wrong_key_fails(tmp_path):
    text = "<!-- fieldc:yaml-fragment -->\n```yaml\nfields:\n  margn: 0.2\n```\n"
    ((block, after),) = _page(tmp_path, text)
    with pytest.raises(InputError, match="did you mean 'margin'"):
        check_block(block, after, tmp_path)


def test_a_fragment_is_checked_with_the_machine_it_joins(tmp_path):
    # 11 fields are more than the base machine's LMS111 stores with host selection
    text = "<!-- fieldc:yaml-fragment -->\n```yaml\nfields:\n  count: 11\n```\n"
    ((block, after),) = _page(tmp_path, text)
    with pytest.raises(InputError, match="offers at most 10 fields"):
        check_block(block, after, tmp_path)


def test_a_search_with_a_wrong_key_fails(tmp_path):
    text = "<!-- fieldc:yaml-search -->\n```yaml\nmounts:\n  positon: {x: [0], y: [1]}\n```\n"
    ((block, after),) = _page(tmp_path, text)
    with pytest.raises(InputError, match="did you mean 'position'"):
        check_block(block, after, tmp_path)


def test_an_error_example_must_fail(tmp_path):
    # a machine that loads, marked as an error example
    text = (
        "<!-- fieldc:yaml-error a.yaml -->\n```yaml\n" + BASE.read_text() + "```\n\n```text\n```\n"
    )
    (block, after), _ = _page(tmp_path, text)
    with pytest.raises(pytest.fail.Exception):
        check_block(block, after, tmp_path)


def test_an_error_example_must_show_the_loaders_message(tmp_path):
    bad = "```yaml\nname: 7x\narm: {}\nscanner: {}\n```\n"
    shown_text = "```text\na.yaml:2:1: name: something else\n```\n"
    (block, after), _ = _page(tmp_path, "<!-- fieldc:yaml-error a.yaml -->\n" + bad + shown_text)
    with pytest.raises(AssertionError, match="does not show"):
        check_block(block, after, tmp_path)

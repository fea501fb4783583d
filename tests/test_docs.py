"""The user guide's code runs, and its pages are all in the site and link to files that exist.

Conventions of ``docs/guide/*.md`` (the tests below hold the pages to them):

* Every block fenced as plain ```` ```python ```` runs as written. The blocks of one page run
  in order, top to bottom, in one namespace of their own, like the cells of a notebook, in a
  fresh temporary working directory (files an example writes go there), with matplotlib's
  Agg backend. A :class:`~feedback_ik.FeedbackIKWarning` the example does not catch fails it.
* Code that must not run (a viewer that plays until Ctrl-C, a loop that waits for a robot) is
  fenced as ```` ```text ````; shell commands as ```` ```bash ````. A ```` ```python ```` fence
  with anything after the language name is refused, so a block is never skipped by accident.
* Each ``feedback-ik ...`` line of a ```` ```bash ```` block parses with the command line's own
  parser (the flags exist; nothing is run), and each ``python examples/X.py`` names a file.
* Every guide page is in ``mkdocs.yml``'s nav, and no page of ``docs/`` links to a file that
  does not exist, or to a heading or API entry that is not there.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
import re
import runpy
import shlex
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest
import tomllib
import yaml
from markdown.extensions.toc import slugify

import feedback_ik as fik

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
GUIDE = DOCS / "guide"
PAGES = sorted(GUIDE.glob("*.md"))

_FENCE = re.compile(r"^(?P<indent>[ ]*)(?P<ticks>`{3,})(?P<info>.*)$")
_LINK = re.compile(r"!?\[[^\]]*\]\((?P<target>[^)\s]+)(?:\s+\"[^\"]*\")?\)")


@dataclass(frozen=True)
class Block:
    """One fenced code block of a page: its info string (``python``, ``bash``...), the line of
    its opening fence (1-based) and its code, dedented to the fence."""

    info: str
    line: int
    code: str


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of a Markdown page, in order."""
    found: list[Block] = []
    lines = page.read_text(encoding="utf-8").splitlines()
    index = 0
    while index < len(lines):
        opening = _FENCE.match(lines[index])
        if opening is None:
            index += 1
            continue
        indent, ticks = len(opening["indent"]), opening["ticks"]
        body: list[str] = []
        end = index + 1
        while end < len(lines) and lines[end].strip() != ticks:
            body.append(lines[end][indent:] if lines[end][:indent].strip() == "" else lines[end])
            end += 1
        assert end < len(lines), f"{page.name}: the fence opened at line {index + 1} is never closed"
        found.append(Block(opening["info"].strip(), index + 1, "\n".join(body) + "\n"))
        index = end + 1
    return found


def prose(page: Path) -> str:
    """A page's text without its code blocks (links and headings live there)."""
    lines = page.read_text(encoding="utf-8").splitlines()
    kept, fence = [], None
    for line in lines:
        opening = _FENCE.match(line)
        if fence is None and opening is not None:
            fence = opening["ticks"]
        elif fence is not None and line.strip() == fence:
            fence = None
        elif fence is None:
            kept.append(line)
    return "\n".join(kept)


def test_the_guide_has_pages() -> None:
    assert len(PAGES) >= 10, [page.name for page in PAGES]
    assert not (DOCS / "guide.md").exists(), "docs/guide.md was split into docs/guide/; it should be gone"


@pytest.mark.parametrize("page", PAGES, ids=lambda page: page.stem)
def test_python_fences_follow_the_convention(page: Path) -> None:
    for block in blocks(page):
        if block.info.startswith("python"):
            assert block.info == "python", (
                f"{page.name}, line {block.line}: ```{block.info}; a python block runs, so it is fenced as plain "
                "```python; fence code that must not run as ```text"
            )


@pytest.mark.parametrize("page", PAGES, ids=lambda page: page.stem)
def test_python_blocks_run(page: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    with contextlib.suppress(ImportError):
        import matplotlib

        matplotlib.use("Agg")
    namespace: dict[str, object] = {"__name__": f"docs_{page.stem}"}
    runnable = [block for block in blocks(page) if block.info == "python"]
    for number, block in enumerate(runnable, start=1):
        where = f"docs/guide/{page.name}, python block {number} (line {block.line})"
        with warnings.catch_warnings():
            warnings.simplefilter("error", fik.FeedbackIKWarning)
            try:
                exec(compile(block.code, where, "exec"), namespace)
            except Exception as error:
                pytest.fail(f"{where} raised {type(error).__name__}: {error}\n\n{traceback.format_exc()}")


def _parser():
    from feedback_ik.cli import parser

    return parser()


@pytest.mark.parametrize("page", PAGES, ids=lambda page: page.stem)
def test_shell_lines_name_real_flags_and_files(page: Path) -> None:
    for block in blocks(page):
        if block.info not in ("bash", "sh", "console"):
            continue
        for offset, line in enumerate(block.code.splitlines(), start=1):
            where = f"docs/guide/{page.name}, line {block.line + offset}"
            words = shlex.split(line, comments=True)
            for command in _commands(words):
                if command[:1] == ["feedback-ik"]:
                    output = io.StringIO()
                    with contextlib.redirect_stdout(output), contextlib.redirect_stderr(output):
                        try:
                            _parser().parse_args(command[1:])
                        except SystemExit as stop:
                            assert stop.code == 0, f"{where}: {' '.join(command)}\n{output.getvalue()}"
                elif command[:1] == ["python"] and len(command) > 1:
                    if command[1] == "-m":
                        assert importlib.util.find_spec(command[2]) is not None, f"{where}: no module {command[2]}"
                    elif command[1].endswith(".py"):
                        assert (ROOT / command[1]).is_file(), f"{where}: no file {command[1]}"


def _commands(words: list[str]) -> list[list[str]]:
    """The commands of one shell line, split at ``|``, ``&&`` and ``;``."""
    commands, current = [], []
    for word in words:
        if word in ("|", "&&", ";", "||"):
            commands.append(current)
            current = []
        else:
            current.append(word)
    commands.append(current)
    return [command for command in commands if command]


def _nav_files(entry: object) -> list[str]:
    if isinstance(entry, str):
        return [entry]
    if isinstance(entry, list):
        return [name for item in entry for name in _nav_files(item)]
    if isinstance(entry, dict):
        return [name for value in entry.values() for name in _nav_files(value)]
    return []


def test_every_guide_page_is_in_the_nav() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    nav = _nav_files(config["nav"])
    for page in PAGES:
        assert f"guide/{page.name}" in nav, f"docs/guide/{page.name} is not in mkdocs.yml's nav"
    for name in nav:
        assert (DOCS / name).is_file(), f"mkdocs.yml's nav names {name}, which is not in docs/"


def _headings(page: Path) -> set[str]:
    """The anchors of a page's headings, as the toc extension makes them."""
    return {slugify(match.group(1).strip(), "-") for match in re.finditer(r"^#+\s+(.+?)\s*#*$", prose(page), re.M)}


def _api_anchor_exists(anchor: str) -> bool:
    """Whether ``api.md`` renders an entry with this id: ``feedback_ik.Name`` for a ``:::``
    entry of the page, or ``feedback_ik.Name.member`` for one of its members (an entry may
    be a module, such as ``feedback_ik.exceptions``)."""
    entries = set(re.findall(r"^::: (\S+)", (DOCS / "api.md").read_text(encoding="utf-8"), re.M))
    if anchor in entries:
        return True
    owner, _, member = anchor.rpartition(".")
    if owner not in entries:
        return False
    try:
        target: object = importlib.import_module(owner)
    except ImportError:
        module, _, name = owner.rpartition(".")
        target = getattr(importlib.import_module(module), name, None)
    return target is not None and hasattr(target, member)


@pytest.mark.parametrize("page", sorted(DOCS.rglob("*.md")), ids=lambda page: str(page.relative_to(DOCS)))
def test_links_reach_files_and_anchors(page: Path) -> None:
    for match in _LINK.finditer(prose(page)):
        target = match["target"]
        if re.match(r"^[a-z]+:", target):
            continue  # http:, https:, mailto:
        path, _, anchor = target.partition("#")
        file = page if not path else (page.parent / path).resolve()
        where = f"docs/{page.relative_to(DOCS)}: link {target}"
        assert file.is_file(), f"{where}: no file {file}"
        assert DOCS in file.parents, f"{where}: outside docs/, which the site does not hold"
        if anchor and file.suffix == ".md":
            if file.name == "api.md" and anchor.startswith("feedback_ik."):
                assert _api_anchor_exists(anchor), f"{where}: api.md has no entry {anchor}"
            else:
                assert anchor in _headings(file), f"{where}: {file.name} has no heading #{anchor}"


def test_ci_runs_the_readmes_test_command() -> None:
    """``.ci/run`` runs the README's test line as the README writes it (read from the README
    by ``.ci/readme_test_command.py``), and runs no other test command: CI and a new user
    cannot diverge. The line installs every extra the project declares."""
    root = ROOT
    helper = runpy.run_path(str(root / ".ci" / "readme_test_command.py"))
    command = helper["test_command"]((root / "README.md").read_text(encoding="utf-8"))
    install, *rest = command.split(" && ")
    assert rest == ["feedback-ik precompile", "pytest"], command
    # The package and the benchmarks' project beside it, each with every extra it declares.
    extras = re.fullmatch(r"pip install -e '\.\[([a-z,]+)\]' -e '\./bench\[([a-z,]+)\]'", install)
    assert extras is not None, install
    for given, project in zip(extras.groups(), ("pyproject.toml", "bench/pyproject.toml"), strict=True):
        declared = tomllib.loads((root / project).read_text(encoding="utf-8"))["project"]["optional-dependencies"]
        assert set(given.split(",")) == set(declared), project
    ci = (root / ".ci" / "run").read_text(encoding="utf-8")
    assert "readme_test=$(python .ci/readme_test_command.py)" in ci
    assert 'eval "$readme_test"' in ci.splitlines()
    commands = [line.strip() for line in ci.splitlines() if line.strip() and not line.strip().startswith("#")]
    others = [line for line in commands if re.search(r"\bpytest\b|\bprecompile\b", line) and "readme_test" not in line]
    assert not others, others


def test_the_command_line_guide_lists_every_subcommand_and_counts_them() -> None:
    """docs/guide/cli.md said five subcommands when there were eight."""
    from feedback_ik.cli import COMMANDS

    text = (DOCS / "guide" / "cli.md").read_text()
    table = text.split("| command | what it does |", 1)[1].split("\n\n", 1)[0]
    listed = re.findall(r"^\| `([a-z-]+)` \|", table, flags=re.MULTILINE)
    working = [name for name, module in COMMANDS.items() if module != "moved"]
    assert listed == working
    words = {3: "three", 4: "four", 5: "five", 6: "six", 7: "seven", 8: "eight", 9: "nine", 10: "ten"}
    assert f"`feedback-ik` has {words[len(working)]} subcommands" in text

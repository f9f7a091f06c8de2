"""The repository stands alone: no file sends the reader outside it, and every link resolves.

Someone with a fresh clone must be able to build, install and run the helmet from what is in
it. So no file may point at reference material that is not shipped (a sibling ``shared/``
folder, ``HARDWARE.md``, ``CONTRACTS.md``, ``ARCHITECTURE.md``, ``STYLE.md``, a machine path),
and no relative path may climb above the repository root.

Scope: every text file of the repository (README, ``docs/``, ``src/``, ``maps/``, ``systemd/``,
``examples/``, ``.ci/``, ``pyproject.toml`` and ``tests/``, test data included), except this
file, which has to spell the patterns it forbids, and generated or local output (``.git``,
``.venv``, caches, ``*.egg-info``). Binary files (PNG, PGM) are skipped. Web addresses are not
paths outside the repository: the test data's READMEs cite their public sources by URL, and
docs may cite papers and standards. Relative paths inside the repository are fine wherever
they are (``examples/*.toml`` name ``../maps/lab/lab.yaml``; tests rewrite that string).

Links: every relative markdown link (and image) in README.md, ``docs/``, ``maps/README.md`` and
the test data's READMEs must name an existing file inside the repository, and a ``#fragment``
into a markdown file must name one of its headings. Plain-text mentions of repository files
(``docs/config.md``, ``examples/sim.toml``, ``src/uwbnav/drivers/uart.py``, ...) in the product
must name files that exist, so a renamed page or module cannot leave a dangling pointer; the
tests are left out of this one check, because their fixtures invent such paths inside
temporary directories (``maps/room.yaml`` under ``tmp_path``).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
THIS = Path(__file__).resolve()

#: Top-level entries that are the product (plus the tests); anything else at the root is local.
ROOTS = (
    "README.md",
    "pyproject.toml",
    ".gitignore",
    ".ci",
    "docs",
    "src",
    "maps",
    "systemd",
    "examples",
    "tests",
)
SKIP_DIRS = {".git", ".venv", "__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis", "node_modules"}
BINARY_SUFFIXES = {".png", ".pgm", ".jpg", ".jpeg", ".gif", ".wav", ".pyc", ".so", ".gz", ".zip"}

#: (pattern, what it is). Upper-case file names are matched case-sensitively: the repository's
#: own ``docs/architecture.md`` and ``docs/hardware.md`` are lower case.
FORBIDDEN: tuple[tuple[re.Pattern[str], str], ...] = (
    (re.compile(r"(?<![\w-])shared/", re.IGNORECASE), "a shared/ folder outside the repository"),
    (re.compile(r"\bHARDWARE\.md\b"), "HARDWARE.md (not part of the repository)"),
    (re.compile(r"\bCONTRACTS\.md\b"), "CONTRACTS.md (not part of the repository)"),
    (
        re.compile(r"\bARCHITECTURE\.md\b"),
        "ARCHITECTURE.md (not part of the repository; see docs/architecture.md)",
    ),
    (re.compile(r"\bSTYLE\.md\b"), "STYLE.md (not part of the repository)"),
    (re.compile(r"(?<![\w.~-])/work/"), "a path on the development machine"),
)

#: A relative path that starts by going up: ``../x``, ``../../x``.
UP_PATH = re.compile(r"(?<![\w./-])((?:\.\./)+)([\w.@+-][\w./@+-]*)?")

#: Repository files named in plain text.
MENTION = re.compile(
    r"(?<![\w./-])((?:docs|maps|examples|systemd|src|tests|\.ci)/[\w./-]*[\w-]"
    r"\.(?:md|toml|yaml|py|sh|service|png|pgm|json|jsonl|txt))(?![\w/])"
)

MD_LINK = re.compile(r"!?\[[^\]\n]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
MD_REF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+\"[^\"]*\")?\s*$", re.MULTILINE)
SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
FENCE = re.compile(r"^\s{0,3}(```|~~~).*?^\s{0,3}\1[^\n]*$", re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"`[^`\n]*`")


def product_files() -> Iterator[Path]:
    """Every text file in scope, this test excluded."""
    for name in ROOTS:
        top = REPO / name
        if top.is_file():
            yield top
            continue
        if not top.is_dir():
            continue
        for p in sorted(top.rglob("*")):
            rel = p.relative_to(REPO).parts
            if any(part in SKIP_DIRS or part.endswith(".egg-info") for part in rel):
                continue
            if not p.is_file() or p.suffix.lower() in BINARY_SUFFIXES or p.resolve() == THIS:
                continue
            yield p


def read_text(p: Path) -> str | None:
    """The file's text, or None for a binary file."""
    data = p.read_bytes()
    if b"\0" in data:
        return None
    return data.decode("utf-8", errors="replace")


def markdown_files() -> list[Path]:
    """README.md, docs/*.md, maps/README.md and the test data's READMEs."""
    out = [REPO / "README.md", REPO / "maps" / "README.md"]
    out += sorted((REPO / "docs").glob("*.md"))
    out += sorted((REPO / "tests" / "data").rglob("README.md"))
    return [p for p in out if p.is_file()]


def line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def inside_repo(p: Path) -> bool:
    try:
        p.resolve().relative_to(REPO)
    except ValueError:
        return False
    return True


def slug(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = CODE_SPAN.sub(lambda m: m.group(0).strip("`"), heading.strip()).lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors_of(md: Path) -> set[str]:
    text = FENCE.sub("", md.read_text(encoding="utf-8"))
    return {slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, re.MULTILINE)}


def links_of(md: Path) -> Iterator[tuple[int, str]]:
    """(line, target) of every inline and reference-style link outside code."""
    raw = md.read_text(encoding="utf-8")
    # Blank out code (keeping the line count) so examples in code are not taken for links.
    text = FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), raw)
    text = CODE_SPAN.sub(lambda m: " " * len(m.group(0)), text)
    for rx in (MD_LINK, MD_REF):
        for m in rx.finditer(text):
            yield line_of(text, m.start()), m.group(1)


def test_the_scan_sees_the_product():
    files = {p.relative_to(REPO).as_posix() for p in product_files()}
    for must in (
        "README.md",
        "docs/hardware.md",
        "docs/formats.md",
        "src/uwbnav/drivers/uart.py",
        "maps/README.md",
        "systemd/uwbnav.service",
        "pyproject.toml",
        ".ci/setup",
        "examples/helmet.toml",
        "tests/data/README.md",
    ):
        assert must in files, f"{must} is not scanned"
    assert THIS.relative_to(REPO).as_posix() not in files


def test_no_file_refers_to_anything_outside_the_repository():
    problems = []
    for p in product_files():
        text = read_text(p)
        if text is None:
            continue
        rel = p.relative_to(REPO).as_posix()
        for rx, what in FORBIDDEN:
            for m in rx.finditer(text):
                problems.append(f"{rel}:{line_of(text, m.start())}: {m.group(0)!r}: {what}")
        for m in UP_PATH.finditer(text):
            target = (p.parent / (m.group(1) + (m.group(2) or ""))).resolve()
            if not inside_repo(target):
                problems.append(
                    f"{rel}:{line_of(text, m.start())}: {m.group(0)!r} climbs out of the repository"
                )
    assert not problems, "references outside the repository:\n" + "\n".join(problems)


@pytest.mark.parametrize("md", markdown_files(), ids=lambda p: p.relative_to(REPO).as_posix())
def test_every_relative_markdown_link_resolves(md):
    problems = []
    for line, target in links_of(md):
        if SCHEME.match(target) or target.startswith("//"):
            continue  # a web address or mailto:
        path_part, _, fragment = target.partition("#")
        dest = md if not path_part else (md.parent / path_part)
        where = f"{md.relative_to(REPO).as_posix()}:{line}: ({target})"
        if not inside_repo(dest):
            problems.append(f"{where} points outside the repository")
            continue
        if not dest.exists():
            problems.append(f"{where}: no such file")
            continue
        if fragment and dest.suffix == ".md" and fragment not in anchors_of(dest):
            problems.append(f"{where}: {dest.name} has no heading #{fragment}")
    assert not problems, "broken links:\n" + "\n".join(problems)


def test_files_named_in_text_exist():
    problems = []
    for p in product_files():
        if p.relative_to(REPO).parts[0] == "tests" and p.name != "README.md":
            continue  # fixtures name paths they create under tmp_path
        text = read_text(p)
        if text is None:
            continue
        for m in MENTION.finditer(text):
            name = m.group(1)
            if not (REPO / name).exists():
                problems.append(f"{p.relative_to(REPO).as_posix()}:{line_of(text, m.start())}: {name}")
    assert not problems, "files named but not in the repository:\n" + "\n".join(problems)


def test_the_patterns_catch_what_they_must_and_only_that():
    def forbidden(text: str) -> list[str]:
        return [what for rx, what in FORBIDDEN if rx.search(text)]

    bad = [
        "Wiring and firmware: ../shared/HARDWARE.md",
        "see shared/CONTRACTS.md",
        "as CONTRACTS.md defines",
        "(HARDWARE.md §7)",
        "ARCHITECTURE.md of the project",
        "STYLE.md says",
        "/work/main/maps/lab.yaml",
    ]
    for text in bad:
        assert forbidden(text), text
    good = [
        "docs/architecture.md",
        "docs/hardware.md",
        "Shared fixtures",
        "/usr/share/sounds",
        "a shared world",
    ]
    for text in good:
        assert not forbidden(text), text
    # Climbing out: from docs/, one ../ is the repository root, two leave it.
    ups = [m.group(0) for m in UP_PATH.finditer("[a](../maps/README.md) and ../../outside/x.md")]
    assert ups == ["../maps/README.md", "../../outside/x.md"]
    assert inside_repo(REPO / "docs" / ups[0]) and not inside_repo(REPO / "docs" / ups[1])
    assert [m.group(1) for m in MENTION.finditer("see docs/config.md, `examples/sim.toml`.")] == [
        "docs/config.md",
        "examples/sim.toml",
    ]
    assert [m.group(1) for m in MENTION.finditer("/etc/systemd/system/uwbnav.service")] == []


def test_links_and_headings_are_read_like_github_does(tmp_path):
    md = tmp_path / "page.md"
    md.write_text(
        "# Title\n\n## 3.1.4 Choosing the anchors: the `anchors …` line\n\n"
        "[a](other.md#x) ![img](pic.png) [web](https://example.org/a) [ref]\n\n"
        "```\n[not a link](nowhere.md)\n```\n`[nor this](nowhere.md)`\n\n[ref]: ../up.md\n",
        encoding="utf-8",
    )
    assert [t for _, t in links_of(md)] == ["other.md#x", "pic.png", "https://example.org/a", "../up.md"]
    assert anchors_of(md) == {"title", "314-choosing-the-anchors-the-anchors--line"}
    assert slug("## 1. Parts".lstrip("# ")) == "1-parts"

"""Every citation in the repository points at something in the repository.

Scans the package (``nao_fusion/**/*.py`` and ``*.toml``, ``pyproject.toml``), the notebooks
(cell sources), ``tests/``, ``benchmarks/``, ``tools/``, ``README.md``, ``figures/README.md``,
``docs/*.md`` and ``data_manifests/*.toml`` for

(a) citations of files outside the repository: the original architecture brief, the thesis
    notes, the peer survey, the stack notes and the style brief of the project's set-up
    (their names are spelled out in :data:`OUTSIDE` below), ``../shared``, absolute
    ``/work/`` paths, and numbered issues ("issue 4") that a reader cannot open;
(b) relative markdown links ``[text](path)`` (resolved against the file's folder; a
    ``#fragment`` into a markdown file must name an anchor or a heading there), backticked
    repository paths such as ``docs/design.md`` or ``nao_fusion/core/belief.py`` (resolved
    against the repository root), and section citations ``docs/design.md §4.7`` /
    ``docs/thesis.md §2.5.1`` (the section must have an anchor in that file).

All offences are reported together, one ``file:line`` each (docs/design.md §8).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SELF = Path(__file__).resolve()

#: (pattern, what it is) — citations of files that are not in the repository.
OUTSIDE: tuple[tuple[re.Pattern[str], str], ...] = (
    (re.compile(r"\bDESIGN\b(?:\.md)?"), "the original design brief (cite docs/design.md)"),
    (re.compile(r"thesis_facts"), "the thesis notes (cite docs/thesis.md)"),
    (re.compile(r"\bpeers\.md"), "the peer survey (cite docs/design.md §7)"),
    (re.compile(r"stack_notes"), "the stack notes (cite docs/design.md §7.2)"),
    (re.compile(r"\bSTYLE\.md"), "the style brief (cite docs/design.md)"),
    (re.compile(r"\.\./shared\b|\bshared/[\w.-]+\.md"), "a path outside the repository"),
    (re.compile(r"(?<![\w.~-])/work/"), "an absolute path of the build machine"),
    (re.compile(r"\bissues?\s+#?\d+", re.IGNORECASE), "a numbered issue a reader cannot open"),
)

#: Top folders whose backticked paths are checked.
_TOP = r"(?:nao_fusion|docs|figures|tests|benchmarks|tools|notebooks|data_manifests)"
BACKTICK_PATH = re.compile(rf"`{{1,2}}({_TOP}/[A-Za-z0-9_./-]*)`{{1,2}}")
MD_LINK = re.compile(r"!?\[[^\]\n]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
SECTION = re.compile(r"docs/(design|thesis)\.md,?\s+§\s*(\d+(?:\.\d+)*)")
#: Paths that are placeholders or build outputs, not files of the repository.
PLACEHOLDER = re.compile(r"[<>*{}$]|\bNN_|/build/")
ANCHOR = re.compile(r"""<a\s+(?:id|name)=["']([^"']+)["']""")


def _files() -> list[Path]:
    patterns = [
        "nao_fusion/**/*.py",
        "nao_fusion/**/*.toml",
        "pyproject.toml",
        "notebooks/*.ipynb",
        "tests/**/*.py",
        "benchmarks/**/*.py",
        "README.md",
        "figures/README.md",
        "docs/*.md",
        "data_manifests/*.toml",
        "tools/**/*",
    ]
    out: set[Path] = set()
    for pattern in patterns:
        for path in ROOT.glob(pattern):
            if path.is_file() and "__pycache__" not in path.parts and "build" not in path.parts:
                if path.resolve() != SELF:
                    out.add(path)
    return sorted(out)


def _chunks(path: Path) -> list[tuple[str, str, bool]]:
    """(location prefix, text, is markdown) of each part of ``path`` to scan."""
    if path.suffix == ".ipynb":
        cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
        rel = path.relative_to(ROOT)
        out = []
        for i, cell in enumerate(cells):
            src = cell.get("source", "")
            text = "".join(src) if isinstance(src, list) else src
            out.append((f"{rel} cell {i}", text, cell.get("cell_type") == "markdown"))
        return out
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return []
    return [(str(path.relative_to(ROOT)), text, path.suffix == ".md")]


def _slug(heading: str) -> str:
    """GitHub's anchor of a markdown heading."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def _anchors(md: Path) -> set[str]:
    text = md.read_text(encoding="utf-8")
    ids = set(ANCHOR.findall(text))
    for line in text.splitlines():
        m = re.match(r"#{1,6}\s+(.*)", line)
        if m:
            ids.add(_slug(m.group(1)))
    return ids


_ANCHOR_CACHE: dict[Path, set[str]] = {}


def _anchors_of(md: Path) -> set[str]:
    if md not in _ANCHOR_CACHE:
        _ANCHOR_CACHE[md] = _anchors(md) if md.is_file() else set()
    return _ANCHOR_CACHE[md]


def _check_text(where: str, base: Path, text: str, markdown: bool) -> list[str]:
    problems = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        at = f"{where}:{lineno}"
        for pattern, what in OUTSIDE:
            for m in pattern.finditer(line):
                problems.append(f"{at}: {m.group(0)!r} — {what}")
        for m in BACKTICK_PATH.finditer(line):
            rel = m.group(1).rstrip("./")
            if PLACEHOLDER.search(rel):
                continue
            if not (ROOT / rel).exists():
                problems.append(f"{at}: `{m.group(1)}` does not exist in the repository")
        for m in SECTION.finditer(line):
            doc, number = m.groups()
            key = "s" + number.replace(".", "-")
            anchors = _anchors_of(ROOT / "docs" / f"{doc}.md")
            if not any(a == key or a.startswith(key + "-") for a in anchors):
                problems.append(f"{at}: docs/{doc}.md has no section §{number}")
        if not markdown:
            continue
        for m in MD_LINK.finditer(line):
            target = m.group(1)
            if re.match(r"[a-zA-Z][a-zA-Z0-9+.-]*:", target) or target.startswith("//"):
                continue
            path_part, _, fragment = target.partition("#")
            path_part = path_part.split("?")[0]
            dest = (base / path_part).resolve() if path_part else None
            if dest is not None and not dest.exists():
                problems.append(f"{at}: link target {target!r} does not exist")
                continue
            md = dest if dest is not None else None
            if fragment and md is not None and md.suffix == ".md":
                if fragment not in _anchors_of(md):
                    problems.append(f"{at}: link {target!r}: no anchor {fragment!r} there")
    return problems


def find_problems() -> list[str]:
    problems: list[str] = []
    for path in _files():
        for where, text, markdown in _chunks(path):
            problems.extend(_check_text(where, path.parent, text, markdown))
    return problems


def test_scanned_files_exist():
    names = {str(p.relative_to(ROOT)) for p in _files()}
    assert "README.md" in names
    assert any(n.startswith("nao_fusion/") for n in names)


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("see DESIGN.md §4.7", 1),
        ("(thesis_facts.md §2.10: NOT FOUND)", 1),
        ("Target (issue 3 §6): 10 ms", 1),
        ("see docs/design.md §4.7 and docs/thesis.md §2.5.1", 0),
        ("see docs/design.md §99.1", 1),
        ("`nao_fusion/no_such_module.py`", 1),
        ("`data_manifests/<name>.toml` and `benchmarks/bench_*.py`", 0),
    ],
)
def test_detector(line, expected):
    assert len(_check_text("x", ROOT, line, markdown=False)) == expected


def test_markdown_links():
    assert _check_text("x", ROOT / "docs", "[map](design.md#s4-7)", markdown=True) == []
    assert len(_check_text("x", ROOT / "docs", "[gone](nothing.md)", markdown=True)) == 1
    assert len(_check_text("x", ROOT / "docs", "[a](design.md#nope)", markdown=True)) == 1
    assert _check_text("x", ROOT, "[web](https://example.org/x.md)", markdown=True) == []


def test_every_citation_is_in_the_repository():
    problems = find_problems()
    assert not problems, (
        f"{len(problems)} citation(s) of something not in the repository "
        "(rewrite them to docs/design.md, docs/thesis.md or docs/glossary.md):\n"
        + "\n".join(problems)
    )

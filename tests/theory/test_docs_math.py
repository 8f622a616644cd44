"""The documentation site renders its equations and shows its figures.

Equations are LaTeX for ``pymdownx.arithmatex`` (``$...$`` inline, ``$$...$$``
displayed), rendered by the KaTeX vendored under ``docs/assets/katex``; none is
left as ASCII code in a code block or a code span.  Every figure page embeds
its reproduced figure, a small PNG beside the page.  The paper is cited with
its two authors.
"""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.md")) + sorted((DOCS / "figures").glob("*.md"))
FIGURES = [f"fig{k}" for k in range(1, 6)]

#: ASCII mathematics as the pages used to write it: an assignment with a power, a sum or a Gamma function
ASCII_EQUATION = re.compile(r"=.*(\^|\bsum_|\bGamma\(|\bsqrt\()|(\^|\bsum_|\bGamma\(|\bsqrt\().*=")
#: ASCII mathematics in a code span: a power of a bracket, a subscripted sum, Gamma(...) or sqrt(...)
ASCII_SPAN = re.compile(r"\^\(|\bsum_[a-z]|\bGamma\(|\bsqrt\(")
#: code spans that are code (regular expressions, option values), not mathematics
CODE_SPANS = {"^[A-Za-z0-9_-]{1,64}$", "s ^ o D v p h < >"}


def _lines(path):
    return path.read_text(encoding="utf-8").splitlines()


def code_blocks(path):
    """The lines of the page's code blocks that could hold prose mathematics: fenced blocks without a
    language or marked ``text``, and indented blocks after a blank line (outside ``$$`` blocks)."""
    found, fence, language, indented, display, previous = [], False, "", False, False, ""
    for line in _lines(path):
        stripped = line.strip()
        if stripped.startswith("```"):
            fence, language = not fence, stripped[3:].strip()
            continue
        if fence:
            if language in ("", "text"):
                found.append(line)
            continue
        if stripped == "$$":
            display = not display
        starts = line.startswith("    ") and stripped and not previous.strip()
        indented = bool(stripped) and line.startswith("    ") and (indented or starts) and not display
        if indented and not stripped.startswith(("*", "-", "|", ">>>", "...")) and "\\" not in line:
            found.append(line)
        previous = line
    return found


def prose(path):
    """The page without its fenced code blocks and doctest lines."""
    kept, fence = [], False
    for line in _lines(path):
        if line.lstrip().startswith("```"):
            fence = not fence
            continue
        if not fence and not line.lstrip().startswith((">>>", "...")):
            kept.append(line)
    return "\n".join(kept)


def test_there_are_pages():
    assert len(PAGES) >= 15 and all(p.exists() for p in PAGES)


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.relative_to(DOCS).as_posix())
def test_no_equation_is_written_in_ascii_code(path):
    blocks = [line for line in code_blocks(path) if ASCII_EQUATION.search(line)]
    assert not blocks, f"{path.name}: an equation in a code block, write it in LaTeX ($$...$$): {blocks[:3]}"
    spans = [
        span for span in re.findall(r"`([^`\n]+)`", prose(path)) if span not in CODE_SPANS and ASCII_SPAN.search(span)
    ]
    assert not spans, f"{path.name}: an equation in a code span, write it in LaTeX ($...$): {spans[:3]}"


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.relative_to(DOCS).as_posix())
def test_display_math_is_closed(path):
    text = prose(path)
    assert text.count("$$") % 2 == 0, f"{path.name}: an unclosed $$ block"
    for paragraph in re.split(r"\n\s*\n", re.sub(r"\$\$.*?\$\$", "", text, flags=re.S)):
        inline = re.sub(r"`[^`]*`", "", paragraph).replace(r"\$", "")
        assert inline.count("$") % 2 == 0, f"{path.name}: an unclosed $ in {paragraph[:80]!r}"


def _config_list(config, key):
    """The items of a top-level list ``key:`` of mkdocs.yml (read as text: the tests need no YAML parser)."""
    block = re.search(rf"^{key}:\n((?:  - .*\n)+)", config, flags=re.M)
    assert block, key
    return [line.split("- ", 1)[1].strip() for line in block.group(1).splitlines()]


def test_the_math_renders_offline():
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    assert re.search(r"^  - pymdownx\.arithmatex:\n      generic: true$", config, flags=re.M)
    assets = _config_list(config, "extra_javascript") + _config_list(config, "extra_css")
    assert all(not a.startswith(("http:", "https:", "//")) for a in assets), "the renderer is vendored"
    for asset in assets:
        assert (DOCS / asset).is_file(), asset
    katex = {"katex.min.js", "contrib/auto-render.min.js", "katex.min.css"}
    assert {f"assets/katex/{name}" for name in katex} <= set(assets)
    fonts = sorted((DOCS / "assets/katex/fonts").glob("*.woff2"))
    css = (DOCS / "assets/katex/katex.min.css").read_text(encoding="utf-8")
    assert fonts and all(f"fonts/{f.name}" in css for f in fonts)
    assert "MIT" in (DOCS / "assets/katex/LICENSE").read_text(encoding="utf-8")


@pytest.mark.parametrize("fig", FIGURES)
def test_every_figure_page_shows_its_figure(fig):
    page = (DOCS / "figures" / f"{fig}.md").read_text(encoding="utf-8")
    images = re.findall(r"!\[([^\]]+)\]\(([^)\s]+)\)", page)
    assert [target for _, target in images] == [f"{fig}.png"], f"{fig}.md embeds {fig}.png, once"
    png = DOCS / "figures" / f"{fig}.png"
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert 500 <= width <= 1000 and 300 <= height <= 1000, (width, height)
    assert len(data) <= 150_000, f"{png.name}: {len(data)} bytes; keep the site small"
    assert f"`kinmix reproduce {fig} --quick`" in page, "the caption names the command that made the picture"


def test_the_paper_is_cited_with_its_two_authors():
    for path in [*PAGES, ROOT / "README.md", ROOT / "ARCHITECTURE.md"]:
        text = " ".join(path.read_text(encoding="utf-8").split())
        # the seed paper's author list had a third name; Gómez González may be cited for other papers
        for wrong in ("Chamorro, Gomez Gonzalez", "Chamorro, Gómez González"):
            assert wrong not in text, path.name
        assert "Garcia Chamorro" not in text, f"{path.name}: García Chamorro"
    for path in (DOCS / "theory.md", DOCS / "errata.md", ROOT / "README.md"):
        text = " ".join(path.read_text(encoding="utf-8").split())
        assert "M. García Chamorro and V. Garzó" in text, path.name

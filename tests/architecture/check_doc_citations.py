#!/usr/bin/env python3
"""Every citation of the project's own documents points at something that is there.

Comments, messages and documents cite README.md by section (README.md, "Metrics") and docs/*.md by
file and numbered section (docs/cost.md §5.3). A README citation must name a heading of README.md or
the bold lead of one of its paragraphs (**Interrupting and resuming a tune.**); a docs citation a
file of docs/ and, with a §, a heading of it numbered so. Every relative Markdown link or image of
README.md and docs/*.md ([text](path), ![alt](path)) must name an existing file. Run with the source
directory; exits 1 and names every citation and link that points nowhere. With --self-test it plants
one of each kind in a copy (a README citation, a docs citation, a link) and checks that all are caught.
"""
import pathlib
import re
import shutil
import sys
import tempfile

SCANNED = ["src", "include", "tests", "bench", "scripts", "cmake", "docs", "schemas", "problems", ".ci"]
TOP_FILES = ["CMakeLists.txt", "README.md"]
SUFFIXES = {".cc", ".hpp", ".h", ".py", ".sh", ".cmake", ".txt", ".md", ".json", ".in", ""}
# README.md, "X" / README.md "X" / README "X" / README's "X" / README.md ("X"; quotes may be escaped in C++ strings.
README_CITATION = re.compile(r'README(?:\.md)?(?:\'s)?,?\s+\(?\\?"([^"\\]+)\\?"')
DOCS_CITATION = re.compile(r'docs/([A-Za-z0-9_\-]+\.md)(?:,?\s*§\s*([0-9]+(?:\.[0-9]+)*))?')
MARKDOWN_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
HEADING = re.compile(r"^#+\s+(.*)$")
BOLD_LEAD = re.compile(r"^\*\*([^*]+?)\.?\*\*")


def readme_anchors(readme: pathlib.Path):
    anchors = []
    for line in readme.read_text().splitlines():
        m = HEADING.match(line) or BOLD_LEAD.match(line)
        if m:
            anchors.append(m.group(1))
    return anchors


def numbered_sections(doc: pathlib.Path):
    sections = set()
    for line in doc.read_text().splitlines():
        m = HEADING.match(line)
        if m:
            number = re.match(r"([0-9]+(?:\.[0-9]+)*)\.?(\s|$)", m.group(1))
            if number:
                sections.add(number.group(1))
    return sections


def scanned_files(root: pathlib.Path):
    files = [root / f for f in TOP_FILES if (root / f).is_file()]
    for folder in SCANNED:
        if (root / folder).is_dir():
            files += [p for p in sorted((root / folder).rglob("*")) if p.is_file() and p.suffix in SUFFIXES]
    return files


def broken_citations(root: pathlib.Path):
    anchors = readme_anchors(root / "README.md")
    sections = {}
    found = []
    for path in scanned_files(root):
        if path.name == pathlib.Path(__file__).name:  # its own examples
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        for number, line in enumerate(text.splitlines(), 1):
            where = f"{path.relative_to(root)}:{number}"
            for m in README_CITATION.finditer(line):
                name = m.group(1).strip()
                if not any(name in anchor for anchor in anchors):
                    found.append(f'{where}: README.md has no section or paragraph "{name}"')
            for m in DOCS_CITATION.finditer(line):
                doc, section = root / "docs" / m.group(1), m.group(2)
                if not doc.is_file():
                    found.append(f"{where}: docs/{m.group(1)} does not exist")
                    continue
                if section is None:
                    continue
                if doc not in sections:
                    sections[doc] = numbered_sections(doc)
                if section not in sections[doc]:
                    found.append(f"{where}: docs/{m.group(1)} has no section §{section}")
    return found


def broken_links(root: pathlib.Path):
    found = []
    for path in [root / "README.md"] + sorted((root / "docs").glob("*.md")):
        if not path.is_file():
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            for m in MARKDOWN_LINK.finditer(line):
                target = m.group(1).split("#")[0]
                if not target or re.match(r"[a-z]+:", target):  # an anchor, http:, mailto:
                    continue
                if not (path.parent / target).exists():
                    found.append(f"{path.relative_to(root)}:{number}: link to {target}, which does not exist")
    return found


def self_test(root: pathlib.Path) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        copy = pathlib.Path(tmp)
        for name in ["README.md"]:
            shutil.copy(root / name, copy / name)
        shutil.copytree(root / "docs", copy / "docs")
        (copy / "src").mkdir()
        planted = copy / "src" / "planted.cc"
        planted.write_text('// README.md, "No Such Section"; docs/cost.md §99.1; README.md, "The two commands"; docs/plant.md §2.1\n')
        found = broken_citations(copy)
        if len(found) != 2 or "No Such Section" not in found[0] or "§99.1" not in found[1]:
            print("self-test: expected exactly the two planted citations caught, got:", found)
            return 1
        before = set(broken_links(copy))  # README's links into results/, not copied
        (copy / "docs" / "planted.md").write_text("[there](plant.md) ![gone](figures/no_such_figure.png)\n")
        found = [f for f in broken_links(copy) if f not in before]
        if len(found) != 1 or "no_such_figure.png" not in found[0]:
            print("self-test: expected exactly the planted link caught, got:", found)
            return 1
    print("self-test: the planted citations and link caught, the good ones passed")
    return 0


def main() -> int:
    root = pathlib.Path(sys.argv[1]).resolve()
    if "--self-test" in sys.argv:
        return self_test(root)
    found = broken_citations(root) + broken_links(root)
    for f in found:
        print(f)
    print(f"{len(found)} citation(s) or link(s) point nowhere")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())

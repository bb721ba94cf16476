#!/usr/bin/env python3
"""Citations of the project's reference documents stay inside the repository and resolve.

Run by CTest as `python3 tests/docs/test_citations.py --source SOURCE_DIR` (or by hand from the
repository root without arguments). Over every file tracked by git (text files only):

- no file cites the old out-of-tree physics notes or a path under `shared/` (the physics reference
  and the design notes were never part of the repository; docs/reference.md and docs/materials.md
  replace them);
- every `docs/NAME.md` a file names exists;
- every section cited as `NAME.md §N` / `docs/NAME.md §N.M` (also lists and ranges such as
  `§5.1, §5.3–5.5` or `§1–2`) exists as a numbered heading (`## N.` / `### N.M`) of docs/NAME.md.
"""
import argparse
import os
import re
import subprocess
import sys
import unittest

SOURCE = None

# Built from pieces so that this file does not match its own patterns.
OLD_NOTES = "physics" + r"\.md"
SHARED_PATH = r"(?<![\w-])(?:\.\./)?" + "shared" + r"/(?:reference|design|house-plan|hooks)\b"
DOC_NAME = r"(?<![\w./-])(?:docs/)?([A-Za-z0-9_-]+)\.md"
SECTION = r"\d+(?:\.\d+)*"
# `reference.md §3.5`, `docs/theory.md §6`, with optional backticks or a bracket between name and §.
CITATION = re.compile(DOC_NAME + r"[`\]\)]?\s*§\s*(" + SECTION + r")((?:\s*(?:–|-|,|and|or|to)\s*§?\s*" +
                      SECTION + r")*)")
CONTINUATION = re.compile(r"(–|-|,|and|or|to)\s*§?\s*(" + SECTION + r")")
DOCS_PATH = re.compile(r"(?<![\w./-])docs/([A-Za-z0-9_-]+\.md)\b")
HEADING = re.compile(r"^#{1,6}\s+§?(" + SECTION + r")\.?\s")


def tracked_files():
    try:
        out = subprocess.run(["git", "-C", SOURCE, "ls-files", "-z"], check=True, capture_output=True).stdout
        return [f for f in out.decode("utf-8", "replace").split("\0") if f]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for root, dirs, names in os.walk(SOURCE):
            dirs[:] = [d for d in dirs if not d.startswith(".") and d != "build"]
            files += [os.path.relpath(os.path.join(root, n), SOURCE) for n in names]
        return files


def read_text(rel):
    path = os.path.join(SOURCE, rel)
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError:
        return None
    if b"\0" in data[:8192]:
        return None
    return data.decode("utf-8", "replace")


def sections_of(doc):
    text = read_text(os.path.join("docs", doc))
    if text is None:
        return None
    found = set()
    in_code = False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            in_code = not in_code
        elif not in_code:
            m = HEADING.match(line)
            if m:
                found.add(m.group(1))
    return found


def cited_sections(first, rest):
    """The sections named by '§first' plus a continuation like '–3.7, §5.1'; a range checks both ends."""
    out = [first]
    for _, number in CONTINUATION.findall(rest):
        out.append(number)
    return out


class Citations(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        this = os.path.relpath(os.path.abspath(__file__), SOURCE)
        cls.texts = {}
        for rel in tracked_files():
            if rel == this:
                continue
            text = read_text(rel)
            if text is not None:
                cls.texts[rel] = text
        cls.sections = {}

    def where(self, rel, text, pos):
        return f"{rel}:{text.count(chr(10), 0, pos) + 1}"

    def test_files_found(self):
        self.assertIn("docs/reference.md", self.texts)
        self.assertIn("docs/materials.md", self.texts)
        self.assertGreater(len(self.texts), 50)

    def test_no_citation_of_out_of_tree_notes(self):
        bad = []
        for rel, text in sorted(self.texts.items()):
            for pattern in (OLD_NOTES, SHARED_PATH):
                for m in re.finditer(pattern, text):
                    bad.append(f"{self.where(rel, text, m.start())}: {m.group(0)!r}")
        self.assertEqual(bad, [], "files cite notes that are not in the repository:\n" + "\n".join(bad))

    def test_cited_docs_exist(self):
        bad = []
        for rel, text in sorted(self.texts.items()):
            for m in DOCS_PATH.finditer(text):
                if not os.path.isfile(os.path.join(SOURCE, "docs", m.group(1))):
                    bad.append(f"{self.where(rel, text, m.start())}: docs/{m.group(1)} does not exist")
        self.assertEqual(bad, [], "\n".join(bad))

    def test_cited_sections_exist(self):
        bad = []
        checked = 0
        for rel, text in sorted(self.texts.items()):
            for m in CITATION.finditer(text):
                doc = m.group(1) + ".md"
                prefixed = m.group(0).startswith("docs/")
                if doc not in self.sections:
                    self.sections[doc] = sections_of(doc)
                sections = self.sections[doc]
                if sections is None:
                    # Another Markdown file (README.md §…, outside docs/) is not checked unless the
                    # citation names docs/ explicitly.
                    if prefixed:
                        bad.append(f"{self.where(rel, text, m.start())}: docs/{doc} does not exist")
                    continue
                for number in cited_sections(m.group(2), m.group(3)):
                    checked += 1
                    if number not in sections:
                        bad.append(f"{self.where(rel, text, m.start())}: {m.group(0).strip()!r}: "
                                   f"docs/{doc} has no section {number}")
        self.assertEqual(bad, [], "citations of missing sections:\n" + "\n".join(bad))
        self.assertGreater(checked, 80, "expected the code's citations of docs/reference.md and materials.md")

    def test_parser(self):
        m = CITATION.search("see docs/reference.md §5.1, §5.3–5.5; thesis §4")
        self.assertEqual(cited_sections(m.group(2), m.group(3)), ["5.1", "5.3", "5.5"])
        m = CITATION.search("(materials.md §1–2)")
        self.assertEqual((m.group(1), cited_sections(m.group(2), m.group(3))), ("materials", ["1", "2"]))
        self.assertIsNone(CITATION.search("thesis §3.4"))
        self.assertTrue(re.search(OLD_NOTES, "in " + "physics" + ".md §1"))
        self.assertTrue(re.search(SHARED_PATH, "`../" + "shared" + "/reference/x`"))


def main():
    global SOURCE
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    args, rest = parser.parse_known_args()
    SOURCE = os.path.abspath(args.source)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()

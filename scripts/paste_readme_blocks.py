#!/usr/bin/env python3
"""Pastes the fresh README result blocks that the tests wrote into target/readme-check/NAME.md
into README.md and the pages of docs/ and docs/guide/ that quote them, between <!-- results:NAME --> and
<!-- /results:NAME -->. Run after an intended change: `cargo test`, then this, then review the
diff. With no names, every block the tests wrote is pasted where it is quoted."""
import pathlib
import re
import sys

root = pathlib.Path(__file__).resolve().parent.parent
fresh_dir = root / "target" / "readme-check"
names = sys.argv[1:] or sorted(p.stem for p in fresh_dir.glob("*.md"))
pages = [root / "README.md"] + sorted((root / "docs").glob("*.md")) + sorted((root / "docs" / "guide").glob("*.md"))
for page in pages:
    text = page.read_text()
    changed = False
    for name in names:
        start, end = f"<!-- results:{name} -->", f"<!-- /results:{name} -->"
        if start not in text:
            continue
        fresh = (fresh_dir / f"{name}.md").read_text().strip()
        pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.S)
        new = pattern.sub(lambda _: f"{start}\n{fresh}\n{end}", text)
        if new != text:
            text, changed = new, True
            print(f"{page.relative_to(root)}: {name}")
    if changed:
        page.write_text(text)

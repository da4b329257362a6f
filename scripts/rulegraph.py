"""The rule graph as a compact mermaid flowchart, from ``snakemake --rulegraph mermaid-js``.

Reads Snakemake's output on stdin and prints the rules left to right, edges sorted (so the text
does not change from run to run), without Snakemake's colours. With ``--readme FILE`` it also
replaces the mermaid block between ``<!-- rulegraph -->`` and ``<!-- /rulegraph -->`` in FILE.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

BEGIN, END = "<!-- rulegraph -->", "<!-- /rulegraph -->"


def compact(text: str) -> str:
    """Snakemake's mermaid rule graph as ``flowchart LR`` with rule names and sorted edges."""
    names = dict(re.findall(r"^\s*(id\d+)\[([^\]]+)\]", text, flags=re.M))
    edges = sorted(
        {(names[a], names[b]) for a, b in re.findall(r"^\s*(id\d+) --> (id\d+)", text, flags=re.M)}
    )
    return "\n".join(["flowchart LR", *(f"    {a} --> {b}" for a, b in edges)]) + "\n"


def readme_block(text: str) -> str | None:
    """The mermaid diagram between the README's markers, or None."""
    m = re.search(re.escape(BEGIN) + r"\n```mermaid\n(.*?)```\n" + re.escape(END), text, re.S)
    return m.group(1) if m else None


def main() -> int:
    """Print the compact graph; rewrite the README block if asked."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--readme", type=Path, help="file whose rulegraph block to rewrite")
    args = parser.parse_args()
    graph = compact(sys.stdin.read())
    sys.stdout.write(graph)
    if args.readme:
        text = args.readme.read_text()
        if readme_block(text) is None:
            print(f"{args.readme}: no {BEGIN} ... {END} block", file=sys.stderr)
            return 1
        block = f"{BEGIN}\n```mermaid\n{graph}```\n{END}"
        pattern = re.escape(BEGIN) + r".*?" + re.escape(END)
        args.readme.write_text(re.sub(pattern, lambda _: block, text, count=1, flags=re.S))
    return 0


if __name__ == "__main__":
    sys.exit(main())

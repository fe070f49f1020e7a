"""Print the import graph of grainsound/ and analysis/ as a Mermaid flowchart, or refresh it in
docs/architecture.md (``--write``); exits non-zero if the graph has an import circle.

    .venv/bin/python scripts/tools/import_graph.py [--write]
"""

import sys
from pathlib import Path

from grainsound.common.architecture import find_cycle, import_graph, mermaid

ROOT = Path(__file__).resolve().parents[2]
graph = import_graph(ROOT)
text = mermaid(graph)
if "--write" in sys.argv[1:]:
    doc = ROOT / "docs" / "architecture.md"
    head, rest = doc.read_text().split("```mermaid\n", 1)
    doc.write_text(head + "```mermaid\n" + text + "\n```" + rest.split("\n```", 1)[1])
else:
    print(text)
cycle = find_cycle(graph)
if cycle:
    raise SystemExit("import circle: " + " -> ".join(cycle))

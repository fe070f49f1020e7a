"""Print the import graph of grainsound/ and analysis/ as a Mermaid flowchart (docs/architecture.md).

    .venv/bin/python scripts/import_graph.py > /tmp/graph.mmd
"""

from pathlib import Path

from grainsound.architecture import find_cycle, import_graph, mermaid

graph = import_graph(Path(__file__).resolve().parent.parent)
cycle = find_cycle(graph)
print(mermaid(graph))
if cycle:
    raise SystemExit("import circle: " + " -> ".join(cycle))

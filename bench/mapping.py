"""Every mapping figure of issue 3 in one run, peers side by side, as Markdown tables.

    python -m bench.mapping          (from the repository root)

Run benches as modules: `python bench/mapping.py` would let this file shadow the
`mapping` package.
"""

from __future__ import annotations

from bench import mapping_grid, mapping_plan


def main() -> None:
    print("## Occupancy grid and logs\n")
    mapping_grid.main([])
    print("\n## Frontiers, A*, rooms")
    mapping_plan.main([])


if __name__ == "__main__":
    main()

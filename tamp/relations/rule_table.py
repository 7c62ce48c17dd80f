"""The rule-base table of docs/relations.md: every category's attributes and what it can carry.

``python -m tamp.relations.rule_table`` prints it; a test checks the docs hold exactly this table.
"""

from __future__ import annotations

from tamp.catalogue import CATALOGUE, category_supports

HEADER = (
    "| category | shape | size x × y × z [m] | footprint [m] | base [m] | mass [kg] | rigid | top surface "
    "| top size [m] | load [kg] | can carry directly on top (nominal masses) |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)


def catalogue_table() -> str:
    """Markdown rows, largest footprint first, with the categories each one carries (rules 1-4)."""
    cats = sorted(CATALOGUE.values(), key=lambda c: (-c.footprint, c.name))
    rows = [HEADER]
    for c in cats:
        carries = [o.name for o in cats if o is not c and category_supports(c, o)]
        sx, sy, sz = c.size
        rows.append(
            f"| {c.name} | {c.shape} | {sx:.3f} × {sy:.3f} × {sz:.3f} | {c.footprint:.3f} | {c.base:.3f} "
            f"| {c.mass:.2f} | {'yes' if c.rigid else 'no'} | {c.top_surface} | {c.top_size:.3f} "
            f"| {c.load_capacity:.1f} | {', '.join(carries) if carries else '— (carries nothing)'} |"
        )
    return "\n".join(rows)


if __name__ == "__main__":
    print(catalogue_table())

"""The eight place categories of the paper, in the classifier's output order."""

from __future__ import annotations

CATEGORIES: tuple[str, ...] = (
    "corridor",
    "doorway",
    "great_hall",
    "laboratory",
    "office",
    "seminar_room",
    "study_room",
    "water_room",
)
"""Category names as machine identifiers; `display_name` gives the paper's spelling."""


def display_name(category: str) -> str:
    """'great_hall' -> 'great hall'."""
    return category.replace("_", " ")


def category_index(category: str) -> int:
    """Index of `category` in `CATEGORIES`; accepts 'great hall' as well as 'great_hall'.

    Raises ValueError naming the value when it is not one of the eight categories.
    """
    key = category.strip().lower().replace(" ", "_")
    try:
        return CATEGORIES.index(key)
    except ValueError:
        raise ValueError(
            f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}"
        ) from None

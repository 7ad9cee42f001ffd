"""Design studies (Braghin et al. 2006 §6.2): one base simulation, parameter variations.

A study varies any field of the simulation SPEC document (vehicle, track, wear law, update
rule) over a list of values; each variant is an ordinary simulation, so the service fans them
out to its workers and :func:`comparison_table` sets their lives to each limit side by side.
Fields are named by a dotted path into the document, with list indices as numbers, e.g.
``"vehicle.parameters.bogie_wheelbase_m"`` or ``"track.sections.0.radius_m"``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any


class StudyError(ValueError):
    """A study names a field that the base document does not have, or gives a bad document."""


def _walk(
    document: Any, parts: Sequence[str], path: str, add_missing: bool
) -> tuple[Any, str | int]:
    node = document
    for depth, part in enumerate(parts[:-1]):
        node = _child(node, part, path, depth, add_missing)
    last = parts[-1]
    if isinstance(node, list):
        return node, _index(node, last, path)
    if isinstance(node, dict):
        if last not in node and not add_missing:
            raise StudyError(f"{path}: field {last!r} does not exist in the base document")
        return node, last
    raise StudyError(f"{path}: {'.'.join(parts[:-1])} is not an object or a list")


def _index(node: list[Any], part: str, path: str) -> int:
    if not part.lstrip("-").isdigit():
        raise StudyError(f"{path}: {part!r} must be a list index")
    index = int(part)
    if not -len(node) <= index < len(node):
        raise StudyError(f"{path}: index {index} is out of range (length {len(node)})")
    return index


def _child(node: Any, part: str, path: str, depth: int, add_missing: bool) -> Any:
    if isinstance(node, list):
        return node[_index(node, part, path)]
    if isinstance(node, dict):
        if part not in node:
            if not add_missing:
                raise StudyError(f"{path}: field {part!r} does not exist in the base document")
            node[part] = {}
        return node[part]
    raise StudyError(f"{path}: element {depth} ({part!r}) is inside a value, not an object")


def set_field(
    document: Mapping[str, Any],
    path: str,
    value: Any,
    *,
    validate: Callable[[dict[str, Any]], object] | None = None,
    add_missing: bool | None = None,
) -> dict[str, Any]:
    """Return a deep copy of ``document`` with the field at dotted ``path`` set to ``value``.

    Parameters
    ----------
    document : mapping
        The base document (not changed).
    path : str
        Dotted field path, list items by index (``"track.sections.0.radius_m"``).
    value
        The new value (copied).
    validate : callable, optional
        The schema's check of a whole document, raising ``ValueError`` (pydantic's
        ``ValidationError`` is one) when it is invalid. Without it, ``path`` must name a field
        the document has, so that a typo cannot silently add one; with it, missing objects and
        the field are added (a choice left at its default is absent from dumped documents)
        and the schema refuses a misspelt field instead.
    add_missing : bool, optional
        Whether missing objects and the field are added; by default, when ``validate`` is
        given. ``True`` without ``validate`` is for a caller that checks the document itself:
        after setting several fields (a check after each could refuse a combination half set),
        or to keep the schema's parsed result (the service's studies).

    Raises
    ------
    StudyError
        When ``path`` is malformed, names no field (without ``validate``), indexes outside a
        list, or gives a document that ``validate`` refuses (its message is kept).
    """
    if not path or any(not part for part in path.split(".")):
        raise StudyError(f"bad field path {path!r}")
    variant = copy.deepcopy(dict(document))
    if add_missing is None:
        add_missing = validate is not None
    parent, key = _walk(variant, path.split("."), path, add_missing=add_missing)
    parent[key] = copy.deepcopy(value)
    if validate is not None:
        try:
            validate(variant)
        except ValueError as error:
            raise StudyError(f"{path} = {value!r} gives an invalid document: {error}") from error
    return variant


@dataclass(frozen=True)
class Variant:
    """One simulation of a study.

    Attributes
    ----------
    label : str
        ``"path=value"`` for each varied field.
    changes : dict
        ``{path: value}`` applied to the base document.
    document : dict
        The full SPEC document of this variant.
    """

    label: str
    changes: dict[str, Any]
    document: dict[str, Any]


def variants(
    base: Mapping[str, Any],
    variations: Mapping[str, Sequence[Any]],
    *,
    include_base: bool = True,
    validate: Callable[[dict[str, Any]], object] | None = None,
) -> list[Variant]:
    """Expand a study into its simulations: each field varied on its own (one at a time).

    Parameters
    ----------
    base : mapping
        The base SPEC document.
    variations : mapping of str to sequence
        ``{path: [value, ...]}``; every value gives one variant (the paper's study: the bogie
        wheelbase 2.7 m instead of 3.0 m, and the primary longitudinal stiffness +50 %).
    include_base : bool
        Whether the unchanged base is the first variant.
    validate : callable, optional
        The schema's check of a document (see :func:`set_field`): with it, a variation may
        name a field the base leaves out at its default.
    """
    result = [Variant("base", {}, copy.deepcopy(dict(base)))] if include_base else []
    for path, values in variations.items():
        if isinstance(values, str | bytes) or not isinstance(values, Sequence) or not values:
            raise StudyError(f"{path}: the values to study must be a non-empty list")
        for value in values:
            document = set_field(base, path, value, validate=validate)
            result.append(Variant(f"{path}={value!r}", {path: value}, document))
    return result


def comparison_table(
    labels: Sequence[str], lives: Sequence[Mapping[str, float | None]]
) -> list[dict[str, Any]]:
    """Rows ``{"variant": label, <limit>: km, ..., "delta_<limit>_km": ...}`` against the first.

    Parameters
    ----------
    labels : sequence of str
        Variant labels, the reference (usually the base) first.
    lives : sequence of mapping
        Per variant, the mileage at which each limit was reached (``None``: not reached). [km]
    """
    if len(labels) != len(lives) or not labels:
        raise ValueError("labels and lives must be non-empty and of equal length")
    reference = lives[0]
    rows = []
    for label, life in zip(labels, lives, strict=True):
        row: dict[str, Any] = {"variant": label}
        for limit, km in life.items():
            row[limit] = km
            base_km = reference.get(limit)
            row[f"delta_{limit}_km"] = None if km is None or base_km is None else km - base_km
        rows.append(row)
    return rows


@dataclass(frozen=True)
class LifeSpread:
    """A life to one limit over replicate runs (seeds), some of which may not have reached it.

    A run that ended without reaching the limit (a mileage cap, another limit first) is
    censored: its life is only known to exceed the mileage it ended at. An order statistic is
    given only where the censored runs cannot change it, else ``None``.

    Attributes
    ----------
    runs : int
        Finished runs counted.
    reached : int
        Runs that reached the limit.
    min_km, median_km, max_km : float or None
        Shortest, median and longest life over the runs [km].
    """

    runs: int
    reached: int
    min_km: float | None
    median_km: float | None
    max_km: float | None


def life_spread(runs: Sequence[tuple[float | None, float]]) -> LifeSpread:
    """Return the spread of a life to one limit over replicate runs.

    ``runs``: per finished run, ``(life_km, end_km)``: the mileage at which it reached the
    limit (``None``: it did not) and the mileage it ended at [km]. A censored run's life lies
    beyond its ``end_km``, so it stands for any value above that. The k-th smallest life is
    known when every censored run ended at or beyond it, whatever the censored lives are; the
    median of an even count is the mean of its two middle order statistics.
    """
    lives = sorted(km for km, _ in runs if km is not None)
    censored_ends = [end for km, end in runs if km is None]
    n = len(runs)
    lowest_censored = min(censored_ends, default=math.inf)

    def order_statistic(k: int) -> float | None:
        # with the censored lives above every exact one, the k-th smallest (0-based) is an
        # exact life; it stays so for any censored values when none could fall below it
        if k >= len(lives) or lowest_censored < lives[k]:
            return None
        return lives[k]

    if n == 0:
        return LifeSpread(0, 0, None, None, None)
    if n % 2:
        median = order_statistic(n // 2)
    else:
        low, high = order_statistic(n // 2 - 1), order_statistic(n // 2)
        median = None if low is None or high is None else 0.5 * (low + high)
    return LifeSpread(
        runs=n,
        reached=len(lives),
        min_km=order_statistic(0),
        median_km=median,
        max_km=order_statistic(n - 1),
    )

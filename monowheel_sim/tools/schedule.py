# Copyright 2026 monowheel_sim developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""Piecewise-constant schedules typed on the command line, e.g. ``"0:2:0, 10:0.7:0"``.

Shared by ``simulate --segments`` (START:CE:CB) and ``demo --profile`` (TIME:SPEED): items
separated by commas, fields by colons, the first field a start time [s] >= 0.
"""

from __future__ import annotations

from collections.abc import Sequence
import math

__all__ = ['parse_schedule', 'value_at']


def _and(names: Sequence[str]) -> str:
    return names[0] if len(names) == 1 else f'{", ".join(names[:-1])} and {names[-1]}'


def parse_schedule(text: str, fields: Sequence[str], label: str,
                   nonnegative: Sequence[str] = ()) -> list[tuple[float, ...]]:
    """Parse ``text`` into tuples of floats sorted by start time; ValueError if bad.

    ``fields`` names the fields (the first is the start time, always >= 0); ``label`` names an
    item in messages; the fields in ``nonnegative`` must also be >= 0. Every value must be
    finite.
    """
    form = ':'.join(fields)
    at_least = [fields[0], *nonnegative]
    rows: list[tuple[float, ...]] = []
    for item in (s.strip() for s in text.split(',')):
        if not item:
            continue
        parts = item.split(':')
        if len(parts) != len(fields):
            msg = f'{label} {item!r}: expected {form}'
            raise ValueError(msg)
        try:
            row = tuple(float(v) for v in parts)
        except ValueError:
            msg = f'{label} {item!r}: {_and(fields)} must be numbers'
            raise ValueError(msg) from None
        if not all(math.isfinite(v) for v in row) or any(
                row[fields.index(name)] < 0.0 for name in at_least):
            msg = f'{label} {item!r}: need finite values and {_and(at_least)} >= 0'
            raise ValueError(msg)
        rows.append(row)
    if not rows:
        msg = f'{label}: at least one {form} item is needed'
        raise ValueError(msg)
    return sorted(rows)


def value_at(schedule: Sequence[Sequence[float]], t: float, column: int) -> float:
    """Value of ``column`` at time ``t`` [s]: from the last item started by then, else 0.

    An item counts as started 1e-12 s early, so that a start on a step boundary (k * dt,
    rounded) is not missed by one step.
    """
    value = 0.0
    for row in schedule:
        if row[0] <= t + 1e-12:
            value = row[column]
    return value

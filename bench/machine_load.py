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
"""What the machine was doing during a benchmark: CPU shares from /proc/stat (Linux).

Shared by the benchmark scripts (each imports it from its own folder).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ['cpu_times', 'machine']


def cpu_times() -> list[int]:
    """Machine-wide CPU times (user, nice, system, idle, iowait, irq, softirq, steal) [ticks]."""
    return [int(v) for v in Path('/proc/stat').read_text().split('\n', 1)[0].split()[1:9]]


def machine(before: list[int], after: list[int]) -> str:
    """Busy and steal shares of the machine between two :func:`cpu_times` [% of all CPUs]."""
    d = [b - a for a, b in zip(before, after, strict=True)]
    total = sum(d) or 1
    busy = total - d[3] - d[4] - d[7]
    return (f'machine: {100 * busy / total:.0f} % busy, {100 * d[7] / total:.0f} % stolen by '
            f'the hypervisor (of {os.cpu_count()} CPUs), load average '
            f'{" ".join(f"{v:.2f}" for v in os.getloadavg())}')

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
"""numba compilation of the model's step, for the batch integrator (numba is optional).

The scalar model's equations and integrator (:mod:`.dynamics`, :mod:`.integrator`,
:mod:`.actuators`) are plain Python functions of floats and tuples. Here they are registered
with numba (``register_jitable``: still ordinary functions when CPython calls them), so that a
:class:`Kernel` runs the very same code, compiled, for each vehicle of a
batch, in parallel over the cores. Nothing is written twice: what the scalar model computes
and what the batch computes come from one source (``test/test_model_batch.py`` checks they
agree bit for bit).

Without numba (``AVAILABLE`` false) a :class:`Kernel` runs its Python function, where
:func:`prange` is ``range``: the batch still gives the same results, at the scalar model's
speed (about 10 us per vehicle-step instead of about 0.1 us).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
import hashlib
import importlib.util
import inspect
import os
from pathlib import Path
import sys
import types
from typing import Any
import warnings

from . import actuators, dynamics, integrator, powertrain

__all__ = ['AVAILABLE', 'Kernel', 'prange']

try:
    # Only whether numba is installed: importing it takes ~1 s, so that waits for a kernel.
    AVAILABLE: bool = importlib.util.find_spec('numba') is not None
except ValueError:  # pragma: no cover - a broken numba install
    AVAILABLE = False

#: Every function a compiled kernel reaches, by module.
_JITABLE = {
    powertrain: ('curve_segment', 'curve_piece', 'curve_value', 'drive_bound',
                 'braking_bound', 'drive_piece', 'piece_value', 'piece_margin',
                 'envelope_couple'),
    dynamics: ('brake_limit', 'engine_speed', 'engine_side', 'transmitted', 'relative_on',
               'terms', 'loose_terms', 'rolling_forces', 'slipping', 'wheel_stuck',
               'brake_stuck', 'both_stuck', 'engine_couple', 'held', 'relative_couples',
               'solved', '_loose_fx', 'accelerations', 'solve', '_candidate', 'engine_inside',
               'engine_mode', '_below', '_engine_candidate', '_engine_at', '_first_consistent',
               'contact_of', 'mode_at', 'mode_with', '_contact_candidate', 'mode_decided',
               'mode_consistent', 'relative_window', 'engine_margin', 'guard'),
    integrator: ('_rk4', '_rk4_rolling', '_rk4_loose', '_margin', '_locate', '_at_limit',
                 '_snap', '_response', '_kick', 'landing', 'advance_vehicle'),
    actuators: ('limit_values',),
}
#: Inlined into their callers by numba itself (measured: the RK4 step then takes ~190 ns
#: instead of ~270 ns, its four solves no longer being calls with ~25 arguments each). The
#: step itself is inlined into the kernel's loop since the coefficients carry the engine's
#: envelope (50 fields): passed to a call per step they cost 30 to 40 % of the throughput
#: (measured: 0.6 to 0.7 times the throughput before the powertrain; inlined, 0.8 to 1.1
#: times, within the noise of a shared 2-core machine).
_INLINED = {dynamics.solve, dynamics.accelerations, integrator.advance_vehicle}
_registered: set[Callable[..., Any]] = set()
#: LLVM inlining threshold while a kernel compiles (LLVM's -O3 default is 275).
_INLINE_THRESHOLD = 20000


def prange(*args: int) -> range:
    """``range`` in CPython; numba compiles it as its parallel ``prange``."""
    return range(*args)


def _register(functions: Iterable[Callable[..., Any]]) -> None:
    from numba.extending import register_jitable

    for fn in functions:
        if fn not in _registered:
            register_jitable(inline='always' if fn in _INLINED else 'never')(fn)
            _registered.add(fn)


class Kernel:
    """A function compiled by numba on its first call (if numba is installed).

    ``helpers`` are the functions of the kernel's own module that it calls. No fast-math:
    the compiled code does the scalar model's IEEE operations in the same order. ``parallel``
    compiles its ``prange`` loops as numba's parallel loops (a kernel over many vehicles);
    without it a call costs no thread start-up (a kernel of one vehicle).
    """

    def __init__(self, fn: Callable[..., None], helpers: Iterable[Callable[..., Any]] = (),
                 *, parallel: bool = True) -> None:
        """Wrap ``fn``; nothing is compiled before the first call."""
        self.python = fn
        self._helpers = tuple(helpers)
        self._parallel = parallel
        self._compiled: Callable[..., None] | None = None

    @property
    def compiled(self) -> bool:
        """Whether calls run compiled code (after the first call, if numba is installed)."""
        return self._compiled is not None and self._compiled is not self.python

    def __call__(self, *args: Any) -> None:
        """Run the kernel, compiling it first if this is the first call."""
        if self._compiled is not None:
            self._compiled(*args)
            return
        if not AVAILABLE:  # pragma: no cover
            self._compiled = self.python
            self.python(*args)
            return
        self._compiled = self._compile()
        from llvmlite import binding as llvm
        from numba.core.errors import NumbaIRAssumptionWarning

        with warnings.catch_warnings():
            # numba's own pedantic check, about the variables of the inlined solve (the
            # compiled results are checked against CPython's in test/test_model_batch.py).
            warnings.simplefilter('ignore', NumbaIRAssumptionWarning)
            # LLVM's inliner then also inlines the RK4 stages into the step: measured
            # 5.1e6 instead of 3.9e6 vehicle-steps/s on one core, for ~3 s more compilation.
            # A process-wide LLVM option: set for this compilation only, then back to the
            # value of the -O3 pipeline numba uses.
            llvm.set_option('monowheel_sim', f'-inline-threshold={_INLINE_THRESHOLD}')
            try:
                self._compiled(*args)  # compiles (or loads from the cache), then runs
            finally:
                llvm.set_option('monowheel_sim', '-inline-threshold=275')

    def _compile(self) -> Callable[..., None]:
        import numba

        _register(getattr(m, name) for m, names in _JITABLE.items() for name in names)
        _register(self._helpers)
        # The kernel's prange loops are numba's parallel loops.
        fn = self.python
        glob = dict(fn.__globals__, prange=numba.prange)
        source = types.FunctionType(fn.__code__, glob, fn.__name__, fn.__defaults__,
                                    fn.__closure__)
        # numba's cache notices a change of the kernel's file only, not of the functions it
        # calls: a folder named by a digest of all their sources keeps the cache honest.
        config: Any = numba.config
        saved = config.CACHE_DIR
        config.CACHE_DIR = str(cache_dir(self.python))
        try:
            compiled: Callable[..., None] = numba.njit(parallel=self._parallel,
                                                       cache=True)(source)
            return compiled
        finally:
            config.CACHE_DIR = saved


def cache_dir(fn: Callable[..., Any]) -> Path:
    """Folder of the compiled-kernel cache for kernel function ``fn``.

    ``$MONOWHEEL_SIM_CACHE_DIR`` or ``$XDG_CACHE_HOME/monowheel_sim`` (default
    ``~/.cache/monowheel_sim``), then ``numba-<digest>`` of the numba version and the source
    of every module the kernel runs. Delete it at will: the next call compiles again (75 s
    to 3 minutes on a 2-core machine since the kernel holds the tyre's contact model).
    """
    import numba

    base = os.environ.get('MONOWHEEL_SIM_CACHE_DIR') or os.path.join(
        os.environ.get('XDG_CACHE_HOME') or os.path.expanduser('~/.cache'), 'monowheel_sim')
    digest = hashlib.sha256(numba.__version__.encode())
    modules = (*_JITABLE, inspect.getmodule(fn), sys.modules[__name__])
    for module in (m for m in modules if m is not None):
        try:
            digest.update(inspect.getsource(module).encode())
        except (OSError, TypeError):  # no source installed: the compiled module instead
            digest.update(Path(module.__file__ or '').read_bytes())
    return Path(base) / f'numba-{digest.hexdigest()[:16]}'

# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
"""Errors raised by the model core.

Both derive from :class:`ValueError`, so callers that only care about "bad input" can catch
that, while tests and tools can tell a bad parameter from a bad state or input.
"""

__all__ = ['InputError', 'ParameterError']


class ParameterError(ValueError):
    """A vehicle parameter (or a parameter file) is invalid; the message names it and the rule."""


class InputError(ValueError):
    """A state or an input (couple, time step) is non-finite or malformed."""

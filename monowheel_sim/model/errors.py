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
"""Errors raised by the model core.

Both derive from :class:`ValueError`, so callers that only care about "bad input" can catch
that, while tests and tools can tell a bad parameter from a bad state or input.
"""

__all__ = ['InputError', 'ParameterError']


class ParameterError(ValueError):
    """A vehicle parameter (or a parameter file) is invalid; the message names it and the rule."""


class InputError(ValueError):
    """A state or an input (couple, time step) is non-finite or malformed."""

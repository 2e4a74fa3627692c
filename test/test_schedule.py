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
"""Command-line schedules shared by simulate --segments and demo --profile."""

from __future__ import annotations

import pytest

from monowheel_sim.tools.demo import parse_profile, setpoint_at
from monowheel_sim.tools.schedule import parse_schedule, value_at
from monowheel_sim.tools.simulate import parse_segments


def test_items_are_sorted_by_start_and_looked_up_piecewise():
    rows = parse_schedule(' 5:1:2 , 0:3:4,', ('START', 'A', 'B'), 'item')
    assert rows == [(0.0, 3.0, 4.0), (5.0, 1.0, 2.0)]
    assert [value_at(rows, t, 1) for t in (0.0, 4.999, 5.0 - 1e-13, 7.0)] == [3, 3, 1, 1]
    assert value_at([(1.0, 9.0)], 0.5, 1) == 0.0  # nothing started yet


@pytest.mark.parametrize(('text', 'message'), [
    ('0:1', "segment '0:1': expected START:CE:CB"),
    ('0:a:0', "segment '0:a:0': START, CE and CB must be numbers"),
    ('-1:0:0', 'START and CB >= 0'),
    ('0:0:-5', 'START and CB >= 0'),
    ('0:nan:0', 'need finite values'),
    (' , ', 'segment: at least one START:CE:CB item is needed'),
])
def test_bad_segments_are_rejected_with_the_item(text, message):
    with pytest.raises(ValueError, match=message.replace('(', r'\(')):
        parse_segments(text)


def test_profile_allows_negative_speed_but_not_negative_time():
    assert parse_profile('0:-2, 3:4') == [(0.0, -2.0), (3.0, 4.0)]
    assert setpoint_at(parse_profile('0:-2, 3:4'), 3.0) == 4.0
    with pytest.raises(ValueError, match="profile item '-1:2': need finite values and TIME"):
        parse_profile('-1:2')
    with pytest.raises(ValueError, match="profile item '1:x': TIME and SPEED must be numbers"):
        parse_profile('1:x')

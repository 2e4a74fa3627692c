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
"""Parameter declarations, validation and the parameter file."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from monowheel_sim.config import load_parameter_file, load_vehicle, render_parameter_file
from monowheel_sim.model import PARAMETER_NAMES, PARAMETER_SPECS, MonowheelParams, ParameterError
from monowheel_sim.model.params import INERTIA_FLOOR, LENGTH_FLOOR, MASS_FLOOR
from monowheel_sim.tools import generate

ROOT = Path(__file__).resolve().parents[1]


def test_names_are_exactly_the_issue_names():
    curve = tuple(f'engine_curve_{kind}_{k}' for k in range(1, 6) for kind in ('speed',
                                                                              'fraction'))
    names = (
        'wheel_radius', 'wheel_mass', 'wheel_inertia', 'body_mass', 'body_cog_distance',
        'body_cog_angle', 'body_inertia', 'rim_drive_radius', 'pinion_radius', 'gear_ratio',
        'pinion_inertia', 'engine_inertia', 'drivetrain_efficiency',
        'rolling_resistance_length', 'air_drag_coefficient', 'drag_height', 'bearing_damping',
        'friction_coefficient', 'kinetic_friction_coefficient', 'road_grade', 'gravity',
        'max_engine_torque', 'max_engine_power',
        'max_engine_speed', 'max_engine_braking_torque', 'max_engine_braking_power', *curve,
        'max_brake_torque')
    assert names == PARAMETER_NAMES


def test_default_vehicle_is_the_specified_one():
    p = MonowheelParams()
    assert p.to_dict() == {
        'wheel_radius': 0.75, 'wheel_mass': 35.0, 'wheel_inertia': 17.7, 'body_mass': 130.0,
        'body_cog_distance': 0.30, 'body_cog_angle': math.pi / 2, 'body_inertia': 12.0,
        'rim_drive_radius': 0.70, 'pinion_radius': 0.05, 'gear_ratio': 5.0,
        'pinion_inertia': 0.002, 'engine_inertia': 0.003, 'drivetrain_efficiency': 0.95,
        'rolling_resistance_length': 0.009, 'air_drag_coefficient': 0.35, 'drag_height': 0.0,
        'bearing_damping': 0.5, 'friction_coefficient': 0.9,
        'kinetic_friction_coefficient': 0.75, 'road_grade': 0.0, 'gravity': 9.81,
        'max_engine_torque': 10.0, 'max_engine_power': 6000.0,
        'max_engine_speed': 300.0 * math.pi, 'max_engine_braking_torque': 10.0,
        'max_engine_braking_power': 6000.0,
        'engine_curve_speed_1': 0.0, 'engine_curve_fraction_1': 1.0,
        'engine_curve_speed_2': 0.25 * 300.0 * math.pi, 'engine_curve_fraction_2': 1.0,
        'engine_curve_speed_3': 0.5 * 300.0 * math.pi, 'engine_curve_fraction_3': 1.0,
        'engine_curve_speed_4': 0.75 * 300.0 * math.pi, 'engine_curve_fraction_4': 1.0,
        'engine_curve_speed_5': 300.0 * math.pi, 'engine_curve_fraction_5': 1.0,
        'max_brake_torque': 600.0}


def test_derived_quantities_follow_replaced_fields():
    p = dataclasses.replace(MonowheelParams(), gear_ratio=2.0, body_mass=100.0)
    assert p.engine_ratio == pytest.approx(2.0 * 0.70 / 0.05)
    assert p.pinion_ratio == pytest.approx(14.0)
    assert p.total_mass == 135.0
    assert p.system_cog_distance == pytest.approx(100.0 * 0.30 / 135.0)
    assert p.pendulum_moment == pytest.approx(100.0 * 9.81 * 0.30)


def test_int_is_accepted_as_float():
    p = MonowheelParams(wheel_mass=40)
    assert isinstance(p.wheel_mass, float)
    assert p.wheel_mass == 40.0


@pytest.mark.parametrize(('name', 'value', 'match'), [
    ('wheel_radius', 0.0, r'^wheel_radius: must be >= 0.001 m'),
    ('wheel_mass', -1.0, r'^wheel_mass: must be >= 0.1 kg'),
    ('body_inertia', 0.0, r'^body_inertia: must be >= 0.0001 kg m\^2'),
    ('max_brake_torque', 0.0, r'^max_brake_torque: must be > 0 N m'),
    ('rolling_resistance_length', -0.001, r'^rolling_resistance_length: must be >= 0 m'),
    ('air_drag_coefficient', -0.1, r'^air_drag_coefficient: must be >= 0'),
    ('bearing_damping', -0.5, r'^bearing_damping: must be >= 0'),
    ('body_mass', math.nan, r'^body_mass: must be finite'),
    ('gravity', math.inf, r'^gravity: must be finite'),
    ('gear_ratio', '5', r'^gear_ratio: must be a real number, got str'),
    ('gear_ratio', True, r'^gear_ratio: must be a real number, got bool'),
    ('body_cog_angle', 7.0, r'^body_cog_angle: must be <= 6.28'),
    ('body_cog_angle', -7.0, r'^body_cog_angle: must be in \['),
    ('wheel_mass', 35000.0, r'^wheel_mass: must be <= 10000'),
    ('pinion_radius', 0.7, r'^pinion_radius: must be < rim_drive_radius'),
    ('rim_drive_radius', 0.8, r'^rim_drive_radius: must be < wheel_radius'),
    ('rim_drive_radius', 0.75, r'^rim_drive_radius: must be < wheel_radius'),
    # Found by trying: accepted before, and each made a vehicle that is not one.
    ('body_cog_distance', 2.0, r'^body_cog_distance: must be < rim_drive_radius \(0\.7 m\)'),
    ('body_cog_distance', 0.7, r'^body_cog_distance: must be < rim_drive_radius'),
    ('wheel_mass', 1e-300, r'^wheel_mass: must be >= 0\.1 kg, got 1e-300'),
    ('body_mass', 1e-300, r'^body_mass: must be >= 0\.1 kg'),
    ('wheel_inertia', 1e-300, r'^wheel_inertia: must be >= 0\.0001 kg m\^2'),
    ('pinion_radius', 1e-300, r'^pinion_radius: must be >= 0\.001 m'),
    ('body_cog_distance', 1e-300, r'^body_cog_distance: must be >= 0\.001 m'),
])
def test_invalid_values_name_the_parameter_and_rule(name, value, match):
    with pytest.raises(ParameterError, match=match):
        MonowheelParams(**{name: value})


def test_floors_cover_every_mass_inertia_and_length():
    floors = {s.name: s.low for s in PARAMETER_SPECS if s.rule == 'positive'}
    for name in ('wheel_mass', 'body_mass'):
        assert floors[name] == MASS_FLOOR
    for name in ('wheel_inertia', 'body_inertia'):
        assert floors[name] == INERTIA_FLOOR
    for name in ('wheel_radius', 'body_cog_distance', 'rim_drive_radius', 'pinion_radius'):
        assert floors[name] == LENGTH_FLOOR
    for spec in PARAMETER_SPECS:  # the floor itself is valid, just below it is not
        if spec.rule == 'positive' and spec.low > 0.0:
            assert spec.check(spec.low) == spec.low
            with pytest.raises(ParameterError):
                spec.check(spec.low * (1 - 1e-12))


def test_zero_drivetrain_inertia_is_allowed():
    p = MonowheelParams(pinion_inertia=0.0, engine_inertia=0.0)
    assert p.pinion_inertia == 0.0


def test_unknown_key_is_rejected():
    with pytest.raises(ParameterError, match=r'^wheel_raduis: unknown vehicle parameter'):
        MonowheelParams.from_mapping({'wheel_raduis': 0.8})
    assert MonowheelParams.from_mapping({'wheel_radius': 0.8}).wheel_radius == 0.8


def test_parameter_error_is_a_value_error():
    assert issubclass(ParameterError, ValueError)


def test_every_default_satisfies_its_own_rule():
    for spec in PARAMETER_SPECS:
        assert spec.check(spec.default) == spec.default


def test_committed_config_and_docs_are_generated_from_the_specs():
    assert generate.main(['--check']) == 0


def test_default_config_file_loads_to_the_default_vehicle():
    assert load_vehicle(ROOT / 'config' / 'monowheel.yaml') == MonowheelParams()


def test_rendered_file_round_trips_a_modified_vehicle(tmp_path):
    p = dataclasses.replace(MonowheelParams(), wheel_radius=0.8, bearing_damping=0.0)
    path = tmp_path / 'v.yaml'
    path.write_text(render_parameter_file(p), encoding='utf-8')
    assert load_vehicle(path) == p


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / 'bad.yaml'
    path.write_text(text, encoding='utf-8')
    return path


def test_malformed_yaml_names_the_file_and_line(tmp_path):
    path = _write(tmp_path, 'sim_node:\n  ros__parameters:\n    wheel_radius: [0.7\n')
    with pytest.raises(ParameterError, match=r'bad\.yaml: malformed YAML at line \d+'):
        load_parameter_file(path)


def test_missing_section_and_file(tmp_path):
    with pytest.raises(ParameterError, match=r'no section for node /sim_node \(sections: '
                                             r'other_node:\)'):
        load_parameter_file(_write(tmp_path, 'other_node:\n  ros__parameters: {}\n'))
    with pytest.raises(ParameterError, match=r'cannot read parameter file'):
        load_parameter_file(tmp_path / 'missing.yaml')
    with pytest.raises(ParameterError, match=r'bad\.yaml: Cannot have a value before '
                                             r'ros__parameters at line 2'):
        load_parameter_file(_write(tmp_path, 'sim_node:\n  wheel_radius: 0.7\n'))
    with pytest.raises(ParameterError, match=r'bad\.yaml: Sequences cannot be key at line 1'):
        load_parameter_file(_write(tmp_path, '- 1\n- 2\n'))


def test_bad_values_in_a_file_name_file_and_parameter(tmp_path):
    path = _write(tmp_path, 'sim_node:\n  ros__parameters:\n    wheel_mass: -3.0\n')
    with pytest.raises(ParameterError, match=r'bad\.yaml: wheel_mass: must be >= 0\.1 kg'):
        load_vehicle(path)
    path = _write(tmp_path, 'sim_node:\n  ros__parameters:\n    wheel_mas: 3.0\n')
    with pytest.raises(ParameterError, match=r'bad\.yaml: wheel_mas: unknown parameter'):
        load_vehicle(path)


def test_wildcard_section_is_merged_and_overridden(tmp_path):
    path = _write(tmp_path, '/**:\n  ros__parameters:\n    wheel_mass: 40.0\n    gravity: 9.8\n'
                            'sim_node:\n  ros__parameters:\n    gravity: 1.62\n')
    p = load_vehicle(path)
    assert (p.wheel_mass, p.gravity) == (40.0, 1.62)

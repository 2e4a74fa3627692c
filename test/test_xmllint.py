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
"""XML lint, as ament packages have it: ament_xmllint where importable, else lxml.

ament_xmllint runs ``xmllint`` on every XML file and validates it against the schema its
``xml-model`` processing instruction names (package.xml: package_format3.xsd, fetched from the
web). Neither ament_xmllint nor the network is available on the PyPI install path, so there
every XML file (package.xml, the URDF) is parsed with lxml (well-formed, one root), and
package.xml is checked against the REP 149 rules by catkin_pkg (the parser colcon and rosdep
use), which needs no schema download.
"""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
XML_SUFFIXES = ('.xml', '.urdf', '.xacro', '.launch', '.sdf')
SKIP_DIRS = {'.git', '.venv', 'build', 'install', 'log', 'runs', 'node_modules'}


def xml_files() -> list[Path]:
    return sorted(
        p for p in ROOT.rglob('*')
        if p.suffix in XML_SUFFIXES and p.is_file()
        and not SKIP_DIRS & set(p.relative_to(ROOT).parts)
        and not p.relative_to(ROOT).parts[0].startswith('.venv')
    )


def test_there_are_xml_files():
    names = {p.relative_to(ROOT).as_posix() for p in xml_files()}
    assert {'package.xml', 'urdf/monowheel.urdf'} <= names


@pytest.mark.skipif(importlib.util.find_spec('ament_xmllint') is None,
                    reason='ament_xmllint is not installed (no PyPI wheel): test_well_formed '
                           'and test_package_xml_is_valid check the files instead')
def test_xmllint():
    from ament_xmllint.main import main

    rc = main(argv=[str(p) for p in xml_files()])
    assert rc == 0, 'Found errors'


@pytest.mark.parametrize('path', xml_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_well_formed(path):
    from lxml import etree

    tree = etree.parse(str(path), etree.XMLParser(remove_blank_text=False, resolve_entities=False,
                                                  no_network=True))
    assert tree.getroot() is not None
    assert tree.docinfo.xml_version == '1.0'


def test_package_xml_is_valid():
    from catkin_pkg.package import parse_package

    package = parse_package(str(ROOT / 'package.xml'), warnings=(warnings := []))
    package.validate()
    assert package.name == 'monowheel_sim'
    assert package.package_format == 3
    assert not warnings, warnings

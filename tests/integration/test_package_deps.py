"""Every package.xml declares what its code imports, and the packages form the layered graph

    soccer_msgs_py <- {vision, planner, strategy, rf_bridge, sim, recording} <- bringup

with no arrow back up (soccer_console, if present, may use soccer_msgs_py only). Imports are
read with `ast` from every module of every package under src/ (imports inside functions too).
"""
from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / 'src'

# ROS packages: the import name is the package.xml key.
ROS_PACKAGES = {'rclpy', 'std_msgs', 'geometry_msgs', 'sensor_msgs', 'nav_msgs',
                'diagnostic_msgs', 'rosgraph_msgs', 'builtin_interfaces', 'rcl_interfaces',
                'ament_index_python', 'rosidl_runtime_py'}
# Python libraries: the import name -> the rosdep key.
PYTHON_KEYS = {'numpy': 'python3-numpy', 'cv2': 'python3-opencv', 'pymunk': 'python3-pymunk',
               'serial': 'python3-serial', 'mcap': 'python3-mcap', 'rosbags': 'python3-rosbags',
               'zstandard': 'python3-zstandard', 'lz4': 'python3-lz4', 'yaml': 'python3-yaml',
               'networkx': 'python3-networkx', 'scipy': 'python3-scipy', 'PIL': 'python3-pil',
               'aiohttp': 'python3-aiohttp', 'av': 'python3-av'}

MSGS = 'soccer_msgs_py'
MIDDLE = {'soccer_vision', 'soccer_planner', 'soccer_strategy', 'soccer_rf_bridge', 'soccer_sim',
          'soccer_recording'}
ALLOWED = {MSGS: set(), **{p: {MSGS} for p in MIDDLE}, 'soccer_bringup': {MSGS} | MIDDLE,
           'soccer_console': {MSGS}}
# These declare exactly what they import, nothing more.
EXACT = {'soccer_msgs_py', 'soccer_sim', 'soccer_recording'}

PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / 'package.xml').is_file())


def exec_depends(pkg: str) -> set[str]:
    root = ET.parse(SRC / pkg / 'package.xml').getroot()
    assert root.findtext('name') == pkg
    return {e.text.strip() for e in root.iter('exec_depend')}


def imported_top_names(pkg: str) -> dict[str, set[str]]:
    """Top-level names of the absolute imports in the package's modules -> the files."""
    names: dict[str, set[str]] = {}
    for path in sorted((SRC / pkg / pkg).rglob('*.py')):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                tops = [a.name.split('.')[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                tops = [node.module.split('.')[0]]
            else:
                continue
            for t in tops:
                names.setdefault(t, set()).add(path.relative_to(SRC).as_posix())
    return names


def needed_keys(pkg: str) -> dict[str, set[str]]:
    """package.xml keys the imports need -> the files that need them."""
    keys: dict[str, set[str]] = {}
    unknown = []
    for name, files in imported_top_names(pkg).items():
        if name == pkg or name in sys.stdlib_module_names:
            continue
        if name.startswith('soccer_') or name in ROS_PACKAGES:
            key = name
        elif name in PYTHON_KEYS:
            key = PYTHON_KEYS[name]
        else:
            unknown.append(f'{name} (in {", ".join(sorted(files))})')
            continue
        keys.setdefault(key, set()).update(files)
    assert not unknown, (f'{pkg}: no package.xml key known for these imports; add them to '
                         f'this test: {unknown}')
    return keys


def test_the_packages_are_found():
    assert {MSGS, 'soccer_bringup'} | MIDDLE <= set(PACKAGES)


@pytest.mark.parametrize('pkg', PACKAGES)
def test_exec_depend_covers_every_import(pkg):
    needed = needed_keys(pkg)
    missing = {k: sorted(f) for k, f in needed.items() if k not in exec_depends(pkg)}
    assert not missing, f'{pkg}/package.xml lacks <exec_depend> for {missing}'


@pytest.mark.parametrize('pkg', PACKAGES)
def test_soccer_dependencies_are_exactly_the_imported_ones(pkg):
    declared = {d for d in exec_depends(pkg) if d.startswith('soccer_')}
    assert declared == {k for k in needed_keys(pkg) if k.startswith('soccer_')}


@pytest.mark.parametrize('pkg', sorted(EXACT & set(PACKAGES)))
def test_exec_depend_is_exactly_what_the_code_imports(pkg):
    assert exec_depends(pkg) == set(needed_keys(pkg))


@pytest.mark.parametrize('pkg', PACKAGES)
def test_the_graph_has_no_arrow_back_up(pkg):
    assert pkg in ALLOWED, f'{pkg} has no place in the dependency graph of this test'
    used = {k for k in needed_keys(pkg) if k.startswith('soccer_')}
    assert used <= ALLOWED[pkg], f'{pkg} may not use {sorted(used - ALLOWED[pkg])}'

"""The workspace: the ament_python packages that colcon builds, console scripts that exist."""
from __future__ import annotations

import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from rosutil import BIN, ROOT

PACKAGES = sorted(p.parent.name for p in (ROOT / 'src').glob('*/package.xml'))
# INTERFACES.md, "Commands a user runs" (plus the calibration command of the vision issue).
SCRIPTS = ['soccer-sim', 'soccer-vision', 'soccer-planner', 'soccer-strategy',
           'soccer-rf-bridge', 'soccer-record', 'soccer-replay', 'soccer-render', 'soccer-match',
           'soccer-vision-calibrate', 'soccer-tournament', 'soccer-selfplay', 'soccer-console']


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_manifest(pkg):
    d = ROOT / 'src' / pkg
    root = ET.parse(d / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == pkg
    assert root.find('export/build_type').text == 'ament_python'
    for f in (d / 'resource' / pkg, d / 'setup.cfg', d / 'pyproject.toml'):
        assert f.exists(), f


def test_colcon_builds_every_package_as_ament_python(tmp_path):
    colcon = BIN / 'colcon'
    shutil.copytree(ROOT / 'src', tmp_path / 'src',
                    ignore=shutil.ignore_patterns('*.egg-info', '__pycache__'))
    listed = subprocess.run([str(colcon), 'list'], cwd=tmp_path, capture_output=True, text=True,
                            check=True).stdout
    for pkg in PACKAGES:
        assert f'{pkg}\tsrc/{pkg}\t(ros.ament_python)' in listed
    r = subprocess.run([str(colcon), 'build'], cwd=tmp_path, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    for pkg in PACKAGES:
        share = tmp_path / 'install' / pkg / 'share'
        assert (share / 'ament_index' / 'resource_index' / 'packages' / pkg).exists()
        # every parameter file a package ships is installed beside its package.xml
        for cfg in (ROOT / 'src' / pkg / 'config').glob('*.yaml'):
            assert (share / pkg / 'config' / cfg.name).exists(), cfg
    assert (tmp_path / 'install/soccer_planner/lib/soccer_planner/soccer-planner').exists()
    assert list((tmp_path / 'install/soccer_msgs_py').rglob('data/rf_table.json'))


@pytest.mark.parametrize('script', SCRIPTS)
def test_console_script_installed(script):
    assert (BIN / script).exists()


def test_imports_in_venv():
    subprocess.run([sys.executable, '-c', 'import rclpy, soccer_msgs_py'], check=True)

# Copyright 2026 The hilbert_coverage_ros Authors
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

"""Tests for package_files: data files are found with and without a ROS environment."""

import importlib.util
from pathlib import Path
import shutil
import sys

from hilbert_coverage_ros import package_files, policy
from hilbert_coverage_ros.swarm.config import default_params_file
import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = 'hilbert_coverage_ros'
PIP_SHARE = Path(sys.prefix) / 'share' / PACKAGE


def ament_prefix(tmp_path: Path, indexed: bool = True) -> Path:
    """Make an install prefix as colcon lays it out: index marker, params/ and policies/."""
    prefix = tmp_path / 'install'
    share = prefix / 'share' / PACKAGE
    (share / 'params').mkdir(parents=True)
    (share / 'policies').mkdir()
    if indexed:
        index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
        index.mkdir(parents=True)
        (index / PACKAGE).write_text('', encoding='utf-8')
    (share / 'params' / 'only_installed.yaml').write_text('planner:\n', encoding='utf-8')
    (share / 'params' / 'swarm.yaml').write_text('# an older install\n', encoding='utf-8')
    for suffix in ('.json', '.safetensors'):
        shutil.copy(ROOT / 'policies' / ('hppo' + suffix),
                    share / 'policies' / ('installed_only' + suffix))
    return prefix


def test_without_ament_prefix_path_the_source_tree_and_pip_share_are_searched(monkeypatch):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    assert package_files.share_dirs() == [ROOT, PIP_SHARE]
    assert policy.policy_dirs() == [ROOT / 'policies', PIP_SHARE / 'policies']
    assert policy.resolve_policy('hppo_dir') == ROOT / 'policies' / 'hppo_dir'
    assert default_params_file() == ROOT / 'params' / 'swarm.yaml'
    assert default_params_file('absent.yaml') == ROOT / 'params' / 'absent.yaml'
    with pytest.raises(FileNotFoundError) as error:
        policy.resolve_policy('no-such-policy')
    assert str(ROOT / 'policies') in str(error.value)
    assert str(PIP_SHARE / 'policies') in str(error.value)


def test_an_ament_index_that_holds_the_package_is_searched_after_the_source_tree(
        monkeypatch, tmp_path):
    pytest.importorskip('ament_index_python')
    prefix = ament_prefix(tmp_path)
    share = prefix / 'share' / PACKAGE
    monkeypatch.setenv('AMENT_PREFIX_PATH', f'{prefix}:{tmp_path / "elsewhere"}')
    assert package_files.share_dirs() == [ROOT, share, PIP_SHARE]
    assert policy.resolve_policy('installed_only') == share / 'policies' / 'installed_only'
    loaded = policy.load_policy('installed_only')
    assert loaded.metadata == policy.load_policy('hppo').metadata
    assert default_params_file('only_installed.yaml') == (
        share / 'params' / 'only_installed.yaml')
    # The checkout's own files win over an installed copy of the same name.
    assert default_params_file() == ROOT / 'params' / 'swarm.yaml'
    assert policy.resolve_policy('hppo') == ROOT / 'policies' / 'hppo'


def test_an_ament_index_without_the_package_is_skipped(monkeypatch, tmp_path):
    pytest.importorskip('ament_index_python')
    prefix = ament_prefix(tmp_path, indexed=False)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix))
    assert package_files.share_dirs() == [ROOT, PIP_SHARE]
    with pytest.raises(FileNotFoundError, match='installed_only'):
        policy.resolve_policy('installed_only')


def test_without_ament_index_python_the_index_is_not_consulted(monkeypatch, tmp_path):
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(ament_prefix(tmp_path)))
    monkeypatch.setitem(sys.modules, 'ament_index_python', None)
    monkeypatch.setitem(sys.modules, 'ament_index_python.packages', None)
    assert package_files.share_dirs() == [ROOT, PIP_SHARE]


def test_an_installed_copy_searches_the_share_of_its_own_prefix(monkeypatch, tmp_path):
    # The module as colcon (or pip --prefix) installs it: <prefix>/lib/pythonX.Y/site-packages.
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    version = f'python{sys.version_info.major}.{sys.version_info.minor}'
    installed = tmp_path / 'lib' / version / 'site-packages' / PACKAGE / 'package_files.py'
    installed.parent.mkdir(parents=True)
    shutil.copy(ROOT / PACKAGE / 'package_files.py', installed)
    spec = importlib.util.spec_from_file_location('installed_package_files', installed)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.share_dirs() == [tmp_path / 'share' / PACKAGE, PIP_SHARE]


def test_every_folder_of_modules_is_a_package_setup_installs():
    # find_packages skips a folder without __init__.py: it would import from a checkout only.
    folders = {path.parent for path in (ROOT / PACKAGE).rglob('*.py')}
    assert [f for f in folders if not (f / '__init__.py').is_file()] == []


def test_the_readme_layout_table_names_every_module_in_its_folder_row():
    readme = (ROOT / 'README.md').read_text(encoding='utf-8')
    rows = {line.split('|')[1].strip().strip('`'): line.split('|')[2]
            for line in readme.splitlines() if line.startswith(f'| `{PACKAGE}/')}
    missing = []
    for path in sorted((ROOT / PACKAGE).rglob('*.py')):
        if path.name == '__init__.py':
            continue
        folder = path.parent.relative_to(ROOT).as_posix() + '/'
        if f'`{path.stem}`' not in rows.get(folder, ''):
            missing.append(path.relative_to(ROOT).as_posix())
    assert missing == []

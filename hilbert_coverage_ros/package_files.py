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

"""
Where the package's data files (``params/``, ``policies/``) live, in a checkout and when installed.

One search order for every lookup: the source tree, the ament index (a sourced colcon or apt
install), the prefix this module is installed under, then ``sys.prefix`` (a plain pip install).
"""

from pathlib import Path
import sys

PACKAGE = 'hilbert_coverage_ros'


def _source_tree() -> list[Path]:
    root = Path(__file__).resolve().parent.parent
    # A checkout (or colcon --symlink-install) has package.xml beside the package; site-packages
    # does not, and its params/ would be someone else's.
    return [root] if (root / 'package.xml').is_file() else []


def _ament_share() -> list[Path]:
    try:
        from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
    except ImportError:
        return []
    try:
        return [Path(get_package_share_directory(PACKAGE, print_warning=False))]
    except (PackageNotFoundError, OSError):
        # OSError: AMENT_PREFIX_PATH unset or empty (no ROS environment sourced).
        return []


def _install_prefix_share() -> list[Path]:
    # <prefix>/lib/pythonX.Y/site-packages/hilbert_coverage_ros: colcon's install/<pkg>,
    # pip --prefix or --user, Debian's dist-packages; share/ sits under the same prefix.
    package_dir = Path(__file__).resolve().parent
    if package_dir.parent.name not in ('site-packages', 'dist-packages'):
        return []
    return [package_dir.parents[3] / 'share' / PACKAGE]


def share_dirs() -> list[Path]:
    """
    Return the directories that may hold ``params/`` and ``policies/``, in search order.

    The source tree first (a checkout's files win over an older install), then the ament index's
    share directory when ament_index_python is importable and the package is indexed, then the
    share directory of the prefix this module is installed in, then ``sys.prefix/share/<pkg>``
    (pip's data_files). Directories need not exist; duplicates are dropped.
    """
    candidates = (_source_tree() + _ament_share() + _install_prefix_share()
                  + [Path(sys.prefix) / 'share' / PACKAGE])
    dirs: list[Path] = []
    seen: set[Path] = set()
    for candidate in candidates:
        if candidate.resolve() not in seen:
            seen.add(candidate.resolve())
            dirs.append(candidate)
    return dirs

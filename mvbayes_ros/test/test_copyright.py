# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Every source file of the packages names its copyright holder and its licence.

What ament_copyright checks on a ROS install (it is not on PyPI): a copyright line and the
licence of package.xml (MIT, as an SPDX identifier) in the first comment block of each Python
and CMake file of mvbayes_ros, mvbayes_msgs and vendor/.

`python mvbayes_ros/test/test_copyright.py --fix` adds the header where it is missing (after a
shebang line); run it after adding files.
"""
from pathlib import Path
import sys

REPOSITORY = Path(__file__).resolve().parent.parent.parent
PACKAGES = ('mvbayes_ros', 'mvbayes_msgs', 'vendor')
SKIPPED_DIRECTORIES = {'__pycache__', '.pytest_cache', 'build', 'install', 'log'}
HOLDER = 'Copyright 2026 mvbayes_ros maintainers'
LICENSE = 'SPDX-License-Identifier: MIT'
HEADER_LINES = 5  # the header must be within the first lines, as ament_copyright expects


def source_files():
    """Python and CMake files of the packages."""
    for package in PACKAGES:
        for path in sorted((REPOSITORY / package).rglob('*')):
            if SKIPPED_DIRECTORIES & set(path.relative_to(REPOSITORY).parts):
                continue
            if path.is_file() and (path.suffix == '.py' or path.name == 'CMakeLists.txt'):
                yield path


def has_header(path: Path) -> bool:
    """Tell whether the first lines carry the copyright and licence comments."""
    head = path.read_text().splitlines()[:HEADER_LINES]
    comments = [line[1:].strip() for line in head if line.startswith('#')]
    return (any(c.startswith('Copyright ') and 'mvbayes_ros maintainers' in c for c in comments)
            and LICENSE in comments)


def add_header(path: Path):
    """Insert the two header lines at the top (after a shebang)."""
    lines = path.read_text().splitlines(keepends=True)
    at = 1 if lines and lines[0].startswith('#!') else 0
    lines[at:at] = [f'# {HOLDER}\n', f'# {LICENSE}\n']
    path.write_text(''.join(lines))


def test_every_source_file_has_the_copyright_and_license_header():
    files = list(source_files())
    assert len(files) > 50
    missing = [str(p.relative_to(REPOSITORY)) for p in files if not has_header(p)]
    assert not missing, ('no copyright/licence header (run python mvbayes_ros/test/'
                         'test_copyright.py --fix): ' + ', '.join(missing))


def test_the_header_check_tells_headers_apart(tmp_path):
    bare = tmp_path / 'bare.py'
    bare.write_text('#!/usr/bin/env python3\n"""Doc."""\n')
    assert not has_header(bare)
    add_header(bare)
    assert has_header(bare)
    assert bare.read_text().startswith(f'#!/usr/bin/env python3\n# {HOLDER}\n# {LICENSE}\n')
    other = tmp_path / 'other.py'
    other.write_text('# Copyright 2020 Someone Else\n# SPDX-License-Identifier: Apache-2.0\n')
    assert not has_header(other)


if __name__ == '__main__':
    if sys.argv[1:] != ['--fix']:
        sys.exit('usage: test_copyright.py --fix')
    for source in source_files():
        if not has_header(source):
            add_header(source)
            print(f'added the header to {source.relative_to(REPOSITORY)}')

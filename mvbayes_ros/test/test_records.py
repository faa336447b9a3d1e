# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The benchmark records: README numbers match them, provenance, index, resumable runs."""
import json
from pathlib import Path
import re

from mvbayes_ros.tools import regenerate_records as records
import pytest

REPOSITORY = Path(__file__).resolve().parents[2]
README = (REPOSITORY / 'README.md').read_text()
README_FLAT = ' '.join(README.split())     # prose wraps lines anywhere


def _regenerated():
    found = {}
    for spec in records.RECORDS.values():
        path = records.RECORDS_DIR / spec.file
        if path.is_file():
            record = json.loads(path.read_text())
            if isinstance(record, dict) and record.get('regenerated_by'):
                found[spec.name] = record
    return found


def test_readme_quotes_the_regenerated_records():
    tables = records.readme_tables()
    assert 'shelf' in tables                 # the headline table has a regenerated record
    missing = [f'{name}: {row}' for name, rows in tables.items() for row in rows
               if ' '.join(row.split()) not in README_FLAT]
    assert missing == [], 'README figures differ from the records (regenerate_records --tables)'


def test_node_mode_gives_the_in_process_numbers():
    # The README says so: the node run of seed 0 scores as the in-process run of seed 0.
    regenerated = _regenerated()
    if not {'shelf', 'shelf_node'} <= set(regenerated):
        pytest.skip('shelf and shelf_node not both regenerated')
    node = regenerated['shelf_node']['parts']['seed_0']['result']['runs'][0]
    in_process = regenerated['shelf']['parts']['seeds_0_9']['result']['runs'][0]
    assert node['seed'] == in_process['seed'] == 0
    assert node['per_actor'] == in_process['per_actor'] and node['gAvg'] == in_process['gAvg']


def test_readme_links_only_existing_records():
    linked = set(re.findall(r'docs/benchmarks/([\w.-]+\.json)', README))
    assert linked and all((records.RECORDS_DIR / name).is_file() for name in linked)


def test_regenerated_records_carry_provenance():
    regenerated = _regenerated()
    assert regenerated
    for name, record in regenerated.items():
        assert record['record'] == name and record['parts']
        for part in record['parts'].values():
            tool = part['command'].split()[0]
            assert tool in records.TOOL_MODULES
            assert re.fullmatch(r'[0-9a-f]{40}', part['git_commit'])
            assert part['machine']['cpu_count'] >= 1 and part['date'][:2] == '20'
            assert part['result']


def test_index_is_current():
    assert records.INDEX.read_text() == records.index_text(), \
        'docs/benchmarks/README.md is stale: bash scripts/regenerate_records.sh --index-only'
    for name in _regenerated():
        line = next(line for line in records.index_text().splitlines()
                    if f'`--only {name}`' in line)
        assert 'regenerated' in line


FAKE_TOOL = """
import json, sys
from pathlib import Path
args = sys.argv[1:]
counter = Path(args[args.index('--counter') + 1])
counter.write_text(str(int(counter.read_text() or 0) + 1) if counter.exists() else '1')
if '--fail' in args:
    print('something went wrong'); sys.exit(3)
Path(args[args.index('--json') + 1]).write_text(json.dumps({'value': args[-1]}))
"""


@pytest.fixture
def fake_tool(tmp_path, monkeypatch):
    (tmp_path / 'fake_tool_module.py').write_text(FAKE_TOOL)
    monkeypatch.setenv('PYTHONPATH', f'{tmp_path}:' + __import__('os').environ.get(
        'PYTHONPATH', ''))
    monkeypatch.setitem(records.TOOL_MODULES, 'fake_tool', 'fake_tool_module')
    monkeypatch.setattr(records, 'WORK_DIR', tmp_path / 'work')
    return tmp_path / 'counter'


def _spec(*args):
    part = records.Part('only', 'fake_tool', ['--counter', '{work}/../counter', '--json',
                                              records.RESULT, *args])
    return records.RecordSpec('fake', 'fake.json', 'a test', '1 s', lambda options: [part])


def test_parts_are_kept_and_resumed(fake_tool, tmp_path):
    state = {'git_commit': 'a' * 40, 'git_dirty': False, 'local_changes_sha256': None}
    spec = _spec('1')
    part = spec.parts(None)[0]
    counter = tmp_path / 'work' / 'fake' / 'counter'
    entry = records.run_part(spec, part, state, fresh=False, log=lambda *a, **k: None)
    assert entry['result'] == {'value': '1'} and entry['command'].startswith('fake_tool ')
    assert counter.read_text() == '1'
    records.run_part(spec, part, state, fresh=False, log=lambda *a, **k: None)
    assert counter.read_text() == '1'             # kept: not run again
    records.run_part(spec, part, dict(state, git_commit='b' * 40), fresh=False,
                     log=lambda *a, **k: None)
    assert counter.read_text() == '2'             # other source: measured again
    records.run_part(spec, part, dict(state, git_commit='b' * 40), fresh=True,
                     log=lambda *a, **k: None)
    assert counter.read_text() == '3'             # --fresh
    failing = _spec('--fail', '2')
    with pytest.raises(RuntimeError, match='something went wrong'):
        records.run_part(failing, failing.parts(None)[0], state, fresh=False,
                         log=lambda *a, **k: None)


def test_unknown_record_is_refused(capsys):
    assert records.main(['--only', 'shelf,nonsense']) == 2
    assert 'nonsense' in capsys.readouterr().err

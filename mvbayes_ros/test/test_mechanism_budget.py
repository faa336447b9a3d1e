# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The mechanism budget keeps every run in its row and judges it against the seed noise.

Each row switches off what it names, and the rows cover every mechanism the mutation check
does.

The end-to-end test runs the tool on four Shelf frames and a four-frame studio scene and runs
the same configurations again directly: each run's fingerprint (the sum of its output poses)
must be the one of its own row's configuration.
"""
from dataclasses import fields
import importlib.util
import json
from pathlib import Path

from mvbayes_ros.core.tracker_config import TrackerConfig
from mvbayes_ros.tools import mechanism_budget as budget
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _record(scores):
    """Return a record with `scores`: {(row, benchmark): [score per seed]}."""
    runs = {}
    for (row, bench), values in scores.items():
        for seed, value in enumerate(values):
            extra = {'A1': value, 'A3': value, 'track_ids': 3} if bench == 'shelf' else \
                {'mota': value, 'switches': 0}
            runs[budget.run_key(row, bench, seed)] = dict(score=value, digest=value, **extra)
    return {'settings': {}, 'runs': runs}


def test_a_mechanism_pays_costs_or_is_neutral_against_the_shipped_seed_noise():
    shipped = [0.90, 0.91]              # std (ddof 1) 0.00707 > the 0.002 floor
    record = _record({
        ('shipped', 'studio'): shipped, ('shipped', 'family'): [0.80, 0.80],
        ('proposals', 'studio'): [0.85], ('proposals', 'family'): [0.80],
        ('floor depth', 'studio'): [0.95], ('floor depth', 'family'): [0.80],
        ('claimed peaks', 'studio'): [0.90], ('claimed peaks', 'family'): [0.81],
        ('body velocity', 'studio'): [0.80], ('body velocity', 'family'): [0.85],
    })
    rows = {r['row']: r for r in budget.budget_rows(record, ['studio', 'family'])}
    studio = rows['proposals']['benchmarks']['studio']['vs_shipped']
    margin = 2 * 0.00707107 * (1 / 2 + 1 / 1) ** 0.5
    assert studio['delta'] == pytest.approx(0.905 - 0.85)
    assert studio['margin'] == pytest.approx(margin, rel=1e-4)
    assert studio['verdict'] == 'pays'
    # Identical shipped seeds: the floor MIN_NOISE holds the margin (0.002 x 2 x 1.22).
    family = rows['claimed peaks']['benchmarks']['family']['vs_shipped']
    assert family['noise'] == budget.MIN_NOISE['family']
    assert family['verdict'] == 'costs'
    claimed_studio = rows['claimed peaks']['benchmarks']['studio']['vs_shipped']
    assert claimed_studio['verdict'] == 'neutral' and claimed_studio['identical']
    assert not family['identical']
    assert rows['proposals']['verdict'] == 'pays'          # pays on one, neutral on the other
    assert rows['floor depth']['verdict'] == 'costs'
    assert rows['claimed peaks']['verdict'] == 'costs'
    assert rows['body velocity']['verdict'] == 'mixed'
    assert 'verdict' not in rows['shipped']
    table = budget.markdown_table(record, ['studio', 'family'])
    line = next(t for t in table.splitlines() if t.startswith('| proposals |'))
    assert line.endswith('| pays |') and '+0.0550' in line
    line = next(t for t in table.splitlines() if t.startswith('| claimed peaks |'))
    assert '+0.0050 (0.0173, output = shipped) | neutral |' in line
    # A benchmark not yet run leaves the verdict partial.
    assert budget.budget_rows(record, ['studio', 'family', 'shelf'])[1]['verdict'] == \
        'pays (partial)'


def test_every_row_switches_a_mechanism_off_and_none_is_missing():
    defaults = {f.name: f.default for f in fields(TrackerConfig)}
    assert set(budget.SWITCHED_OFF) <= set(dict(budget.MECHANISMS))
    for name, overrides in budget.MECHANISMS:
        assert overrides, name
        on = budget.SWITCHED_OFF.get(name)
        for field, off in overrides.items():
            if on is None:
                assert defaults[field] != off, f'{name}: {field} is off by default already'
            else:           # switched off by default: its row switches it on
                assert defaults[field] == off and on[field] != off, name
        TrackerConfig(**overrides)      # a valid configuration
        TrackerConfig(**(on or {}))
    # Every 'setting' mutation of scripts/mutation_check.py beyond the paper is a row here,
    # with the same values: the two lists of mechanisms cannot drift apart.
    spec = importlib.util.spec_from_file_location('mutation_check',
                                                  ROOT / 'scripts' / 'mutation_check.py')
    mutation_check = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mutation_check)
    paper = {'resampling', 'refinement'}
    forced = {}
    for name, (apply, kind) in mutation_check.MUTATIONS.items():
        if kind == 'setting':
            values = dict(zip(apply.__code__.co_freevars,
                              (c.cell_contents for c in apply.__closure__)))['values']
            if not set(values) & paper:
                forced[name.split(':')[0]] = values
    assert forced == dict(budget.MECHANISMS)


def test_the_tool_keeps_each_run_in_its_own_row(tmp_path):
    record_path = tmp_path / 'budget.json'
    rows = ['wide candidates', 'proposals']
    argv = ['--only', *rows, '--benchmarks', 'shelf,studio', '--seeds', '2', '--row-seeds',
            '1', '--shelf-last-frame', '303', '--studio-scenes', '1', '--studio-frames', '4',
            '--json', str(record_path), '--frame-cache', str(tmp_path / 'frames')]
    assert budget.main(argv) == 0
    record = json.loads(record_path.read_text())
    assert sorted(record['runs']) == sorted(
        budget.run_key(row, bench, seed) for bench in ('shelf', 'studio')
        for row, seeds in (('shipped', 2), (rows[0], 1), (rows[1], 1)) for seed in range(seeds))
    assert not (tmp_path / 'frames').exists()      # the frame cache is removed at the end
    # The record's command can be run again as written: a name of two words stays one.
    assert "--only 'wide candidates' proposals --benchmarks" in record['commands'][0]
    shelf = budget.ShelfBenchmark(303, 'nose_first')
    studio = budget.FamilyBenchmark('studio', 'studio', 1, 4, 'nose_first')
    overrides = dict(budget.MECHANISMS)
    for bench in (shelf, studio):
        digests = set()
        for row in ['shipped'] + rows:
            direct = bench.run({**overrides.get(row, {}), 'num_threads': 1}, 0)
            stored = record['runs'][budget.run_key(row, bench.key, 0)]
            assert stored['digest'] == direct['digest'], (row, bench.key)
            assert stored['score'] == pytest.approx(direct['score'])
            digests.add(direct['digest'])
        assert len(digests) == 3, 'the rows must differ for this test to see a swap'
    # The table's deltas are the shipped mean minus the row's run.
    table = {r['row']: r for r in record['table']}
    shipped = [record['runs'][budget.run_key('shipped', 'studio', s)]['score'] for s in (0, 1)]
    off = record['runs'][budget.run_key('proposals', 'studio', 0)]['score']
    assert table['proposals']['benchmarks']['studio']['vs_shipped']['delta'] == \
        pytest.approx(sum(shipped) / 2 - off)
    assert '| proposals | proposal_fraction: 0 |' in record_path.with_suffix('.md').read_text()
    # Started again with the same settings, nothing is re-run; with others, it refuses.
    assert budget.main(argv) == 0
    assert json.loads(record_path.read_text())['runs'] == record['runs']
    assert budget.main(argv[:-4] + ['--studio-frames', '5', '--json', str(record_path)]) == 2


def test_a_row_switches_several_mechanisms_off_together():
    rows = dict(budget.rows_of(None, [['exclusion prior', 'wide candidates']]))
    # Alone, --off-together runs the shipped row and the joint row only, named in table order.
    assert list(rows) == ['shipped', 'wide candidates + exclusion prior']
    assert rows['wide candidates + exclusion prior'] == {'refine_wide_fraction': 0.0,
                                                         'exclusion_radius': 0.0}
    with_single = [n for n, _ in budget.rows_of(['proposals'], [['proposals', 'floor depth']])]
    assert with_single == ['shipped', 'proposals', 'proposals + floor depth']
    for bad in ([['proposals']], [['proposals', 'no such mechanism']]):
        with pytest.raises(ValueError):
            budget.rows_of(None, bad)
    record = _record({('shipped', 'studio'): [0.90, 0.91],
                      ('wide candidates', 'studio'): [0.90],
                      ('wide candidates + exclusion prior', 'studio'): [0.95]})
    table = {r['row']: r for r in budget.budget_rows(record, ['studio'])}
    assert table['wide candidates + exclusion prior']['verdict'] == 'costs'
    line = next(t for t in budget.markdown_table(record, ['studio']).splitlines()
                if t.startswith('| wide candidates + exclusion prior |'))
    assert '| refine_wide_fraction: 0, exclusion_radius: 0 |' in line


def test_a_second_untuned_family_is_its_own_benchmark():
    args = budget.build_parser().parse_args(
        ['--family', 'entering_hidden', '--family-scenes', '1', '--family2', 'reaching_past',
         '--family2-scenes', '2', '--family2-frames', '7'])
    made = budget.make_benchmarks(args, ['family', 'family2'])
    first, second = made['family'].settings(), made['family2'].settings()
    assert (made['family'].key, first['family'], first['check_seeds']) == \
        ('family', 'entering_hidden', [10])
    assert (made['family2'].key, second['family'], second['frames']) == \
        ('family2', 'reaching_past', 7)
    # Both judge the verdict: a row that costs on the second family only costs overall.
    record = _record({('shipped', 'family'): [0.90, 0.90], ('shipped', 'family2'): [0.80, 0.80],
                      ('floor depth', 'family'): [0.90], ('floor depth', 'family2'): [0.90]})
    row = budget.budget_rows(record, ['family', 'family2'])[1]
    assert row['verdict'] == 'costs'
    assert 'family2: family reaching_past' in budget.describe(
        {'settings': {'family2': second}})


def test_a_mechanism_the_defaults_leave_off_is_measured_switched_on(monkeypatch):
    monkeypatch.setattr(budget, 'SWITCHED_OFF', {'floor depth': {'floor_depth_gain': 0.5}})
    rows = dict(budget.rows_of(['floor depth', 'proposals']))
    assert rows == {'shipped': {}, 'proposals': {'proposal_fraction': 0.0},
                    'floor depth (on)': {'floor_depth_gain': 0.5}}
    # Switched on and better than the shipped (off) tracker: it pays, delta = on - off.
    record = _record({('shipped', 'studio'): [0.90, 0.91], ('floor depth (on)', 'studio'): [0.95],
                      ('proposals', 'studio'): [0.85],
                      ('floor depth', 'studio'): [0.95]})        # an older record's off row
    table = {r['row']: r for r in budget.budget_rows(record, ['studio'])}
    on = table['floor depth (on)']['benchmarks']['studio']['vs_shipped']
    assert on['delta'] == pytest.approx(0.95 - 0.905) and on['verdict'] == 'pays'
    assert table['proposals']['benchmarks']['studio']['vs_shipped']['verdict'] == 'pays'
    assert table['floor depth']['verdict'] == 'costs'
    text = budget.markdown_table(record, ['studio'])
    assert '| floor depth (on) | on: floor_depth_gain: 0.5 |' in text

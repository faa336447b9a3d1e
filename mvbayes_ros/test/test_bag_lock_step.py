# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Lock-step accounting: every frame is recorded, or reported with the reason it is not."""
import json

from mvbayes_ros.tools import frame_accounting as accounting


def test_every_missing_frame_gets_its_reason(tmp_path):
    records = tmp_path / 'tracks.jsonl'
    records.write_text(''.join(json.dumps({'frame': f, 'stamp': f / 25.0, 'tracks': []}) + '\n'
                               for f in (300, 302, 304)))
    report = tmp_path / 'step.json'
    report.write_text(json.dumps({'answered': [300 / 25, 301 / 25, 302 / 25, 304 / 25],
                                  'unanswered': [303 / 25]}))
    missing = accounting.unaccounted_frames(range(300, 306), records, report, 25.0)
    assert missing == {301: accounting.NOT_RECORDED, 303: accounting.NO_ANSWER,
                       305: accounting.NOT_PUBLISHED}
    text = accounting.describe(missing)
    assert '1 frames (303): no answer from the tracker' in text
    assert '(301): the tracker answered, but the recorder did not' in text
    assert accounting.unaccounted_frames([300, 302], records, report, 25.0) == {}
    # No report (real-time mode, or replay died before writing it): nothing was published.
    assert accounting.unaccounted_frames([301], records, tmp_path / 'none', 25.0) == {
        301: accounting.NOT_PUBLISHED}

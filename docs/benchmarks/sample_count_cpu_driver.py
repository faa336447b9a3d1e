# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
# The driver of docs/speed.md "Fewer lookups where a track is certain": interleaved thread-CPU
# times of the shipped tracker and a variant, e.g.
#   python docs/benchmarks/sample_count_cpu_driver.py num_samples_settled=150
"""Interleaved thread-CPU timing: base (num_samples_settled 0) vs variant, speed scenes + Shelf."""
import sys, time, types, statistics, json
import numpy as np, torch
torch.set_num_threads(1)
from mvbayes_ros.core import tracker as tracker_module
tracker_module.time = types.SimpleNamespace(perf_counter=time.thread_time)
from mvbayes_ros.tools import speed_benchmark as sb
from mvbayes_ros.tools import benchmark_datasets as datasets
from mvbayes_ros.core.build import build_tracker

variant = dict(a.split('=') for a in sys.argv[1:])
variant = {k: type_(v) for k, v in variant.items() for type_ in [int if v.isdigit() else float]}
rounds = 2
warmup, frames = 4, 10

def speed_frames(p):
    rig, scene = sb.make_scene(p, 5, warmup + frames, 0, 'shelf_measured')
    occ = sb.ShelfOcclusion(rig, p, 3, 0)
    return rig, [occ.apply(scene.frame(i)) for i in range(len(scene))]

def run(rig, inputs, params, skip):
    tr = build_tracker(rig, dict(params, num_threads=1, seed=0)) if 'shelf' in params.pop('_kind', '') else sb.make_tracker(rig, params)
    cpu, stages, samples = [], {}, []
    for i, f in enumerate(inputs):
        t0 = time.thread_time(); tr.step(f); dt = 1000 * (time.thread_time() - t0)
        if i < skip: continue
        cpu.append(dt); samples.append(tr.last_counts.get('samples', 0))
        for k, v in tr.last_stage_ms.items(): stages.setdefault(k, []).append(v)
    return statistics.median(cpu), {k: statistics.median(v) for k, v in stages.items()}, float(np.mean(samples)), float(np.percentile(cpu, 95))

out = {}
scenes = {p: speed_frames(p) for p in (4, 8, 16)}
ds = datasets.shelf_dataset(None)
sp = {}
for path in ds.params_files: sp.update(datasets.yaml_tracker_params(path))
shelf_inputs = [f for _, _, f in datasets.frame_inputs(ds)]
for r in range(rounds):
    for name, extra in (('base', {}), ('variant', variant)):
        for p, (rig, inputs) in scenes.items():
            res = run(rig, inputs, dict(extra), warmup)
            out.setdefault((name, p), []).append(res)
            print(r, name, p, 'median %.1f ms, samples %.0f' % (res[0], res[2]), {k: round(v, 1) for k, v in res[1].items() if k in ('resample', 'refine', 'estimate', 'predict')}, flush=True)
        res = run(ds.rig, shelf_inputs, dict(sp, **extra, _kind='shelf'), 0)
        out.setdefault((name, 'shelf'), []).append(res)
        print(r, name, 'shelf', 'median %.1f p95 %.1f ms, samples %.0f' % (res[0], res[3], res[2]), {k: round(v, 1) for k, v in res[1].items()}, flush=True)
for name in ('base', 'variant'):
    for r in range(rounds):
        ms = [out[(name, p)][r][0] for p in (4, 8, 16)]
        print(name, 'round', r, 'slope ms/person %.2f' % np.polyfit([4, 8, 16], ms, 1)[0])

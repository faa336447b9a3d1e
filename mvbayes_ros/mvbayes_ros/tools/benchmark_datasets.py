# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""What `shelf_benchmark` runs on: the dataset, its bag, its frames and its ground truth.

Three kinds, one code path (a dataset in the Shelf detection layout, rendered into part fields,
converted to a bag by `data.bags`, replayed through the node or stepped in-process):

- `shelf`: the bundled Shelf session, frames 300..450 (its own numbering), PCP of actors
  A1..A3 with the standard protocol, config/shelf.yaml; with a user's ground truth
  (actorsGT.mat or the Shelf text file) frames 300..600, the full protocol.
- a folder DIR in the detection layout (`data.detection_layout`): any cameras, frames and
  image size, frames numbered from 0; PCP per ground-truth person id and CLEAR MOT when it
  has ground truth.
- `campus_synthetic`: a synthetic scene in front of the real Campus cameras
  (`data.synthetic.make_campus_scene`) written in the detection layout, then handled as a
  DIR, with config/campus.yaml. Synthetic: not a Campus result.
"""
from dataclasses import dataclass, field
import functools
import hashlib
import json
from pathlib import Path
import re
import time
from typing import Callable, Dict, List, Optional


from ..data import bags
from ..data.paths import data_root

SHELF_FIRST, SHELF_LAST = 300, 450
SHELF_REFERENCE = 'paper (Kwon, Tanke and Gall, ACCV 2020) on Shelf: A1 99.5, A3 97.8'


@dataclass
class BenchmarkDataset:
    """Everything a benchmark run needs to know about its dataset."""

    name: str                        # 'shelf', 'detections' or 'campus_synthetic'
    title: str                       # for the printed headers
    source: bags.DetectionSource     # renders a frame's part fields (bag and in-process)
    calibration_file: Path           # what the tracker node loads
    params_files: List[Path]         # node parameter files after config/default.yaml
    frames: List[int]                # the tracked frames (dataset numbers), increasing
    pcp_truth: Dict[int, object]     # {frame: data.shelf.GroundTruthFrame} of tracked frames
    pcp_actors: tuple                # ground-truth ids scored by PCP
    tracking_truth: Dict[int, tuple]  # {frame: (ids, (P, 14, 3))} for CLEAR MOT; {}: none
    actor_label: Callable[[int], str]
    bag_metadata: Dict[str, str]     # what a reusable bag's custom_data must say
    default_bag: Optional[Path]      # None: beside --output
    reference: str = ''              # published figures printed after the table
    figure_frames: List[int] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)

    @property
    def rig(self):
        """Return the camera rig of the dataset."""
        return self.source.rig

    @property
    def frame_rate(self) -> float:
        """Frames per second (stamps are frame / frame_rate)."""
        return float(self.source.frame_rate)

    @property
    def has_ground_truth(self) -> bool:
        """Whether PCP can be scored."""
        return bool(self.pcp_truth)

    @functools.cached_property
    def _source_index(self) -> Dict[int, int]:
        return {frame: i for i, frame in enumerate(self.source.frames)}

    def frame_index(self, frame: int) -> int:
        """Position of a dataset frame number in the source."""
        return self._source_index[frame]


def shelf_dataset(last_frame: Optional[int] = None, ground_truth=None,
                  use_ground_truth: bool = True,
                  head_map: Optional[str] = None) -> BenchmarkDataset:
    """Return the bundled Shelf session, scored on actors A1..A3.

    Without `ground_truth`: frames 300..last_frame (default and at most 450), scored with the
    bundled ground truth. With a ground-truth file of the user's (`shelf_ground_truth`: the
    public actorsGT.mat or the Shelf text layout): frames 300..last_frame (default: the last
    detection frame, 600, the standard protocol), scored wherever that file has the frame.
    Without ground truth (`use_ground_truth` False): frames 300..last_frame (default 600),
    tracked and not scored (e.g. for the consistency report).
    """
    source = bags.ShelfSource(data_root() / 'shelf', head_map=head_map)
    if not use_ground_truth:
        return _unscored_shelf(source, last_frame)
    if ground_truth is None:
        last_frame = SHELF_LAST if last_frame is None else last_frame
        if not SHELF_FIRST < last_frame <= SHELF_LAST:
            # Frames after 450 have no bundled ground truth: never scored, never tuned on.
            raise ValueError(f'--last-frame must lie in {SHELF_FIRST + 1}..{SHELF_LAST} (or '
                             'give --ground-truth for the frames after 450)')
        available, origin = source.dataset.ground_truth, 'bundled ground truth'
    else:
        last_detection = source.frames[-1]
        last_frame = last_detection if last_frame is None else last_frame
        if not SHELF_FIRST < last_frame <= last_detection:
            raise ValueError(f'--last-frame must lie in {SHELF_FIRST + 1}..{last_detection}')
        available, origin = shelf_ground_truth(ground_truth), f'ground truth {ground_truth}'
    frames = [f for f in source.frames if SHELF_FIRST <= f <= last_frame]
    tracked = set(frames)
    truth = {f: gt for f, gt in available.items() if f in tracked}
    actors = (0, 1, 2)
    if not any(a in gt.joints for gt in truth.values() for a in actors):
        raise ValueError(f'{origin} has no actor A1..A3 in frames {frames[0]}..{frames[-1]}')
    covers = scored_coverage(truth, actors)
    return BenchmarkDataset(
        name='shelf', title=f'Shelf, {covers}', source=source,
        calibration_file=data_root() / 'shelf' / 'calibration.json',
        params_files=[config_dir() / 'shelf.yaml'], frames=frames, pcp_truth=truth,
        pcp_actors=actors, tracking_truth={}, actor_label=lambda a: f'A{a + 1}',
        bag_metadata=dict(source.metadata, first_frame=str(SHELF_FIRST)),
        default_bag=Path('out/shelf_bag'), reference=SHELF_REFERENCE,
        figure_frames=[f for f in (320, 380, 440) if f <= last_frame] if last_frame <= SHELF_LAST
        else [340, 470, 560],
        notes=[f'scored: {covers} ({origin})'])


def _unscored_shelf(source, last_frame: Optional[int]) -> BenchmarkDataset:
    last_detection = source.frames[-1]
    last_frame = last_detection if last_frame is None else last_frame
    if not SHELF_FIRST < last_frame <= last_detection:
        raise ValueError(f'--last-frame must lie in {SHELF_FIRST + 1}..{last_detection}')
    frames = [f for f in source.frames if SHELF_FIRST <= f <= last_frame]
    return BenchmarkDataset(
        name='shelf', title=f'Shelf, frames {frames[0]}..{frames[-1]}, not scored',
        source=source, calibration_file=data_root() / 'shelf' / 'calibration.json',
        params_files=[config_dir() / 'shelf.yaml'], frames=frames, pcp_truth={},
        pcp_actors=(0, 1, 2), tracking_truth={}, actor_label=lambda a: f'A{a + 1}',
        bag_metadata=dict(source.metadata, first_frame=str(SHELF_FIRST)),
        default_bag=Path('out/shelf_bag'),
        figure_frames=[f for f in (340, 470, 560) if f <= last_frame],
        notes=['no ground truth: tracks and latency only'])


def shelf_ground_truth(path) -> Dict[int, object]:
    """Read a user's Shelf ground truth: {dataset frame: data.shelf.GroundTruthFrame}.

    - `.mat`: the public actorsGT.mat (`data.dataset_formats.read_actors_gt`); its cell i is
      frame i, as VoxelPose and mvpose index it for frames 300..600.
    - `.txt` (or `.txt.gz`): the Shelf text layout (`data.shelf.read_ground_truth`), whose first
      block is frame 300, or frame A for a file named gt_frames_A_B.txt.
    """
    from ..data.shelf import read_ground_truth
    path = Path(path)
    name = path.name[:-3] if path.name.endswith('.gz') else path.name
    if name.endswith('.mat'):
        from ..data.dataset_formats import read_actors_gt
        return read_actors_gt(path, first_frame=0)
    if name.endswith('.txt'):
        numbered = re.fullmatch(r'gt_frames_(\d+)_\d+\.txt', name)
        return read_ground_truth(path, int(numbered[1]) if numbered else SHELF_FIRST)
    raise ValueError(f'{path}: unknown Shelf ground-truth format (expected actorsGT.mat or the '
                     'Shelf text layout, .txt)')


def scored_coverage(truth: Dict[int, object], actors=(0, 1, 2)) -> str:
    """Say which frames and actors a PCP run scores (actors in no frame are left out).

    E.g. 'frames 300..450 (151 with ground truth), A1 151 frames, A3 151 frames'.
    """
    frames = sorted(truth)
    counts = {a: sum(a in gt.joints for gt in truth.values()) for a in actors}
    cells = [f'A{a + 1} {n} frames' for a, n in counts.items() if n]
    return (f'frames {frames[0]}..{frames[-1]} ({len(frames)} with ground truth), '
            + ', '.join(cells))


def recording_dataset(root, last_frame: Optional[int] = None, ground_truth=None,
                      use_ground_truth: bool = True, frame_rate: float = 25.0,
                      title: Optional[str] = None, name: str = 'detections',
                      params_files=()) -> BenchmarkDataset:
    """Return a folder in the detection layout (data.detection_layout), frames from 0."""
    from ..data.detection_layout import load_detection_recording
    recording = load_detection_recording(root, ground_truth, frame_rate, use_ground_truth)
    last = recording.frames[-1]
    if last_frame is not None:
        if not 0 < last_frame <= last:
            raise ValueError(f'--last-frame must lie in 1..{last} (the recording has '
                             f'{len(recording.frames)} frames, numbered from 0)')
        last = last_frame
    frames = [f for f in recording.frames if f <= last]
    truth = {f: gt for f, gt in recording.ground_truth.items() if f <= last}
    tracking = {f: t for f, t in recording.tracking_truth.items() if f <= last}
    actors = tuple(sorted({int(a) for gt in truth.values() for a in gt.joints}))
    source = bags.DetectionSource(recording, name,
                                  metadata={'fingerprint': fingerprint(recording)})
    notes = []
    if recording.ground_truth_path is not None:
        notes.append(f'ground truth: {recording.ground_truth_path} ({len(truth)} of '
                     f'{len(frames)} tracked frames)')
    else:
        notes.append('no ground truth: tracks and latency only')
    spread = [frames[int(round(q * (len(frames) - 1)))] for q in (0.2, 0.5, 0.8)]
    return BenchmarkDataset(
        name=name, title=title or f'{Path(root)}', source=source,
        calibration_file=recording.calibration_path.resolve(),
        params_files=[Path(p) for p in params_files], frames=frames, pcp_truth=truth,
        pcp_actors=actors, tracking_truth=tracking, actor_label=lambda a: f'id{a}',
        bag_metadata=dict(source.metadata, first_frame='0'), default_bag=None,
        figure_frames=sorted(set(spread)), notes=notes)


def campus_synthetic_dataset(folder, people: int = 3, num_frames: int = 200, seed: int = 0,
                             last_frame: Optional[int] = None, log=print) -> BenchmarkDataset:
    """Write the synthetic Campus scene to `folder` (detection layout) and load it from there."""
    from ..data.synthetic import make_campus_scene, write_detection_layout
    folder = Path(folder)
    settings = {'people': people, 'num_frames': num_frames, 'seed': seed}
    stamp = folder / 'scene.json'
    if not (stamp.is_file() and json.loads(stamp.read_text()) == settings
            and (folder / 'ground_truth.json').is_file()):
        began = time.perf_counter()
        scene = make_campus_scene(people, num_frames, seed)
        write_detection_layout(scene, folder)
        stamp.write_text(json.dumps(settings))
        log(f'wrote the synthetic Campus scene ({people} people, {num_frames} frames, scene '
            f'seed {seed}) to {folder} in {time.perf_counter() - began:.1f} s')
    dataset = recording_dataset(
        folder, last_frame, title=f'synthetic Campus (real Campus cameras, scene seed {seed})',
        name='campus_synthetic', params_files=[config_dir() / 'campus.yaml'])
    dataset.notes.insert(0, 'SYNTHETIC: people from held-out motion capture (Human3.6M S11) '
                         'rendered for the real Campus cameras; not a Campus result')
    return dataset


def fingerprint(recording) -> str:
    """Content hash of a recording's calibration and detection files (bag reuse)."""
    from ..data.shelf import detections_path, resolve
    digest = hashlib.sha1()
    paths = [recording.calibration_path] + [resolve(detections_path(recording.root, c.name))
                                            for c in recording.rig.cameras]
    for path in paths:
        digest.update(path.name.encode() + b'\0' + path.read_bytes())
    return digest.hexdigest()[:16]


def config_dir() -> Path:
    """Return the package's config/ folder (source checkout or installed share)."""
    source = Path(__file__).resolve().parents[2] / 'config'
    if (source / 'shelf.yaml').is_file():
        return source
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('mvbayes_ros')) / 'config'


# -- bag and in-process inputs -----------------------------------------------------------------

def ensure_bag(dataset: BenchmarkDataset, bag: Path, rebuild: bool = False, log=print) -> Path:
    """Build the dataset's bag (its tracked frames) unless a matching one exists.

    An existing bag is reused when its metadata has the dataset's first frame and keys (for a
    recording, the content hash of its files) and at least the tracked frames.
    """
    needed = len(dataset.frames)
    if bag.is_dir() and (bag / 'metadata.yaml').is_file() and not rebuild:
        meta = bags.read_bag_metadata(bag)
        if (all(meta.get(f'mvbayes.{k}') == v for k, v in dataset.bag_metadata.items())
                and meta.get('mvbayes.first_frame') == str(dataset.frames[0])
                and int(meta.get('mvbayes.num_frames', 0)) >= needed):
            return bag
    began = time.perf_counter()
    bag.parent.mkdir(parents=True, exist_ok=True)
    start = dataset.frame_index(dataset.frames[0])
    stats = bags.write_bag(dataset.source, bag, overwrite=True, start=start, count=needed)
    log(f'built {bag} ({stats.frames} frames, {stats.size_bytes / 1e6:.1f} MB) in '
        f'{time.perf_counter() - began:.1f} s')
    return bag


def quantise_uint8(fields):
    """Apply the bag's uint8 encoding and decoding, so in-process input equals the node's."""
    from ..core.fields import decode_uint8, encode_uint8, PartFields
    conf, paf = encode_uint8(fields)
    return PartFields(decode_uint8(conf, False), decode_uint8(paf, True), fields.stride)


def frame_inputs(dataset: BenchmarkDataset):
    """Yield (frame number, stamp, FrameFields) for the tracked frames, as the bag has them."""
    from ..core.fields import FrameFields
    for frame in dataset.frames:
        fields = [None if f is None else quantise_uint8(f)
                  for f in dataset.source.part_fields(dataset.frame_index(frame))]
        stamp = bags.frame_stamp_ns(frame, dataset.frame_rate) / 1e9
        yield frame, stamp, FrameFields.stack(fields, stamp=stamp)


# -- parameters from YAML files ----------------------------------------------------------------

def yaml_tracker_params(path) -> dict:
    """Return the build_tracker parameters a node parameter file sets (in-process runs).

    The `tracker:` section (or `tracker.<name>` keys) by field name and the model choices
    (motion_model, ...); node-only parameters (cameras, sync_*, ...) are left out.
    """
    import yaml
    from ..core.build import MODEL_PARAMETERS
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f'cannot read parameter file {path}: {err}') from err
    params = {}
    for node in (document.values() if isinstance(document, dict) else []):
        values = (node or {}).get('ros__parameters') if isinstance(node, dict) else None
        if not isinstance(values, dict):
            continue
        for key, value in values.items():
            if key == 'tracker' and isinstance(value, dict):
                params.update(value)
            elif str(key).startswith('tracker.'):
                params[str(key)[len('tracker.'):]] = value
            elif key in MODEL_PARAMETERS:
                params[key] = value
    return params

# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""What a 2D part-field network outputs, and how that maps onto the 14-joint model.

A `PartNetworkSpec` describes an OpenPose-style network completely enough to run it and to
read its output: input layout, channel order and normalisation, stride and the pixel of the
first output cell, and the part / limb layout (which output channel holds which part's
confidence map and which pair of channels holds which limb's PAF x and y). The default
network's spec, `COCO18_SPEC`, is stored in the converted ONNX file's metadata; another model
(e.g. an OpenPose BODY_25 export) plugs in with a JSON file of the same fields (see
`load_spec`).

`FieldMapping` turns a spec into the mapping onto the project's joints and limbs
(core.skeleton):

- Confidence maps: a joint takes the channel of the part of the same name; the model's head
  joint (named ``nose``) takes the pixel-wise maximum over the nose, eye and ear channels, as
  the authors' head channel does.
- PAFs: a limb the network has takes its channels (negated when the network's limb points the
  other way). A limb it lacks (the COCO layout has no hip-hip bar; BODY_25 has no neck-hip) is
  composed through a part m that the network links to both ends: the peaks of both ends are
  paired, every pair's affinity is the best chain's weakest link, max over peaks of m of
  min(a(m, first), a(m, second)), with a() the PAF line integral, and the pairs are painted
  as bands (data.render.render_paf), like the BODY_25 detections are (data.body25).

COCO-18 layout of the tf-pose-estimation network (CMU OpenPose COCO model): parts
0 nose, 1 neck, 2-4 right shoulder/elbow/wrist, 5-7 left shoulder/elbow/wrist,
8-10 right hip/knee/ankle, 11-13 left hip/knee/ankle, 14/15 right/left eye, 16/17 right/left
ear, channel 18 background; PAFs start at channel 19, limb k's (x, y) channels are listed in
`COCO18_PAF_CHANNELS` (the order of tf-pose-estimation's CocoPairsNetwork).
"""
from dataclasses import asdict, dataclass, field, fields
import json
from pathlib import Path
from typing import Dict, List, Optional, Tuple

from ..core.skeleton import JOINT_NAMES, LIMB_JOINT_NAMES

COCO18_PART_NAMES = (
    'nose', 'neck', 'right_shoulder', 'right_elbow', 'right_wrist', 'left_shoulder',
    'left_elbow', 'left_wrist', 'right_hip', 'right_knee', 'right_ankle', 'left_hip',
    'left_knee', 'left_ankle', 'right_eye', 'left_eye', 'right_ear', 'left_ear',
)
COCO18_LIMBS = (
    (1, 2), (1, 5), (2, 3), (3, 4), (5, 6), (6, 7), (1, 8), (8, 9), (9, 10), (1, 11),
    (11, 12), (12, 13), (1, 0), (0, 14), (14, 16), (0, 15), (15, 17), (2, 16), (5, 17),
)
# Channel pairs (x, y) inside the 38 PAF channels, per COCO18_LIMBS entry.
COCO18_PAF_CHANNELS = (
    (12, 13), (20, 21), (14, 15), (16, 17), (22, 23), (24, 25), (0, 1), (2, 3), (4, 5),
    (6, 7), (8, 9), (10, 11), (28, 29), (30, 31), (34, 35), (32, 33), (36, 37), (18, 19),
    (26, 27),
)
COCO18_NUM_HEATMAPS = 19  # 18 parts + background
HEAD_JOINT = 'nose'
HEAD_PARTS = ('nose', 'right_eye', 'left_eye', 'right_ear', 'left_ear')
LAYOUTS = ('NHWC', 'NCHW')
CHANNEL_ORDERS = ('bgr', 'rgb')


@dataclass(frozen=True)
class PartNetworkSpec:
    """Everything needed to run a part-field network and read its output (JSON-able)."""

    name: str
    part_names: Tuple[str, ...]
    part_channels: Tuple[int, ...]           # output channel of each part's confidence map
    limbs: Tuple[Tuple[str, str], ...]       # (from part, to part) per PAF limb
    paf_channels: Tuple[Tuple[int, int], ...]  # output channels (x, y) of each limb's PAF
    stride: float = 8.0                      # network input pixels per output cell
    # Network input pixel (x and y) that output cell 0 stands for; cell c is at
    # output_offset_px + c * stride.
    output_offset_px: float = 0.0
    input_layout: str = 'NHWC'
    output_layout: str = 'NCHW'
    channel_order: str = 'bgr'
    mean: Tuple[float, float, float] = (0.0, 0.0, 0.0)  # subtracted, in network channel order
    scale: float = 1.0                       # multiplied after the mean is subtracted
    input_width: int = 432                   # default network input width (pixels)
    size_multiple: int = 8                   # input height is rounded up to a multiple
    input_name: str = ''                     # '' : the model's first input
    output_name: str = ''                    # '' : the model's first output
    head_parts: Tuple[str, ...] = HEAD_PARTS
    peak_threshold: float = 0.1              # peaks used for composed limbs

    def __post_init__(self):
        """Check the spec's consistency (ValueError naming the problem)."""
        if len(self.part_names) != len(self.part_channels):
            raise ValueError('part_names and part_channels differ in length')
        if len(self.limbs) != len(self.paf_channels):
            raise ValueError('limbs and paf_channels differ in length')
        if len(set(self.part_names)) != len(self.part_names):
            raise ValueError('part_names repeat')
        for a, b in self.limbs:
            for name in (a, b):
                if name not in self.part_names:
                    raise ValueError(f'limb ({a}, {b}) names unknown part {name!r}')
        if any(len(pair) != 2 for pair in self.paf_channels):
            raise ValueError('paf_channels must be (x, y) pairs')
        if min(self.part_channels, default=0) < 0 or \
                min((c for p in self.paf_channels for c in p), default=0) < 0:
            raise ValueError('channel indices must be >= 0')
        if self.input_layout not in LAYOUTS or self.output_layout not in LAYOUTS:
            raise ValueError(f'layouts must be one of {LAYOUTS}')
        if self.channel_order not in CHANNEL_ORDERS:
            raise ValueError(f'channel_order must be one of {CHANNEL_ORDERS}')
        if not self.stride > 0 or not self.scale > 0 or len(self.mean) != 3:
            raise ValueError('stride and scale must be > 0 and mean has 3 values')
        if self.input_width < self.size_multiple or self.size_multiple < 1:
            raise ValueError('input_width must be >= size_multiple >= 1')

    @property
    def num_channels(self) -> int:
        """Smallest channel count of an output holding every channel the spec names."""
        used = list(self.part_channels) + [c for pair in self.paf_channels for c in pair]
        return max(used) + 1

    def to_dict(self) -> Dict:
        """Return a JSON-able dict (inverse of `from_dict`)."""
        return asdict(self)

    @staticmethod
    def from_dict(data: Dict) -> 'PartNetworkSpec':
        """Build a spec from a dict; unknown keys raise ValueError."""
        known = {f.name for f in fields(PartNetworkSpec)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f'unknown part network spec keys {unknown} (known: {sorted(known)})')
        values = dict(data)
        for key in ('part_names', 'part_channels', 'head_parts', 'mean'):
            if key in values:
                values[key] = tuple(values[key])
        for key in ('limbs', 'paf_channels'):
            if key in values:
                values[key] = tuple(tuple(pair) for pair in values[key])
        return PartNetworkSpec(**values)

    def replace(self, **changes) -> 'PartNetworkSpec':
        """Copy with some fields changed."""
        data = self.to_dict()
        data.update(changes)
        return PartNetworkSpec.from_dict(data)


COCO18_SPEC = PartNetworkSpec(
    name='openpose_mobilenet_thin_coco18',
    part_names=COCO18_PART_NAMES,
    part_channels=tuple(range(len(COCO18_PART_NAMES))),
    limbs=tuple((COCO18_PART_NAMES[a], COCO18_PART_NAMES[b]) for a, b in COCO18_LIMBS),
    paf_channels=tuple((COCO18_NUM_HEATMAPS + x, COCO18_NUM_HEATMAPS + y)
                       for x, y in COCO18_PAF_CHANNELS),
    stride=8.0,
    # tf-pose-estimation trains on maps shrunk from the image by area averaging: cell c covers
    # input pixels 8c .. 8c + 7, centre 8c + 3.5 (checked by the flip test in
    # test_vision_network.py).
    output_offset_px=3.5,
    input_layout='NHWC', output_layout='NCHW', channel_order='bgr',
    mean=(0.0, 0.0, 0.0), scale=1.0, input_width=432, size_multiple=8,
    input_name='image', output_name='fields',
)


def load_spec(path) -> PartNetworkSpec:
    """Read a spec from a JSON file (the fields of PartNetworkSpec)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f'cannot read part network spec {path}: {err}') from err
    if not isinstance(data, dict):
        raise ValueError(f'{path}: a part network spec is a JSON object')
    return PartNetworkSpec.from_dict(data)


@dataclass(frozen=True)
class ComposedLimb:
    """A model limb the network lacks, composed through part `via` (see module docstring)."""

    limb: int                      # index of the model limb
    via: str                       # network part linking both ends
    first: Tuple[int, int, float]  # PAF (x channel, y channel, sign) oriented via -> first end
    second: Tuple[int, int, float]  # same, via -> second end
    via_channel: int


@dataclass
class FieldMapping:
    """Network channels -> model joints and limbs, derived from a spec."""

    joint_channels: List[Tuple[int, ...]]                  # per model joint
    limb_channels: List[Optional[Tuple[int, int, float]]]  # per model limb (None: composed)
    composed: List[ComposedLimb] = field(default_factory=list)

    @staticmethod
    def from_spec(spec: PartNetworkSpec) -> 'FieldMapping':
        """Derive the mapping; ValueError when a joint or limb cannot be obtained."""
        channel = dict(zip(spec.part_names, spec.part_channels))
        joints = []
        for name in JOINT_NAMES:
            if name == HEAD_JOINT:
                sources = tuple(channel[p] for p in spec.head_parts if p in channel)
            else:
                sources = (channel[name],) if name in channel else ()
            if not sources:
                raise ValueError(f'network {spec.name!r} has no part for joint {name!r}')
            joints.append(sources)
        directed: Dict[Tuple[str, str], Tuple[int, int, float]] = {}
        for (a, b), (cx, cy) in zip(spec.limbs, spec.paf_channels):
            directed.setdefault((a, b), (cx, cy, 1.0))
            directed.setdefault((b, a), (cx, cy, -1.0))
        limbs: List[Optional[Tuple[int, int, float]]] = []
        composed = []
        for index, (a, b) in enumerate(LIMB_JOINT_NAMES):
            if (a, b) in directed:
                limbs.append(directed[(a, b)])
                continue
            via = next((m for m in spec.part_names
                        if (m, a) in directed and (m, b) in directed), None)
            if via is None:
                raise ValueError(f'network {spec.name!r} has no PAF for limb {a}-{b} and no '
                                 'part linked to both of its ends')
            limbs.append(None)
            composed.append(ComposedLimb(index, via, directed[(via, a)], directed[(via, b)],
                                         channel[via]))
        return FieldMapping(joints, limbs, composed)


def describe_mapping(spec: PartNetworkSpec) -> List[str]:
    """Human-readable lines: where each model joint and limb comes from."""
    mapping = FieldMapping.from_spec(spec)
    by_channel = dict(zip(spec.part_channels, spec.part_names))
    lines = []
    for name, sources in zip(JOINT_NAMES, mapping.joint_channels):
        lines.append(f'joint {name}: max of ' + ', '.join(by_channel[c] for c in sources))
    composed = {c.limb: c for c in mapping.composed}
    for index, (a, b) in enumerate(LIMB_JOINT_NAMES):
        if index in composed:
            lines.append(f'limb {a}-{b}: composed via {composed[index].via}')
        else:
            cx, cy, sign = mapping.limb_channels[index]
            negated = ' negated' if sign < 0 else ''
            lines.append(f'limb {a}-{b}: channels ({cx}, {cy}){negated}')
    return lines

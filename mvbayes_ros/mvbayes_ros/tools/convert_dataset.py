# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""convert_dataset: turn a multi-camera dataset into a rosbag2 MCAP bag of part fields.

    convert_dataset --dataset shelf --output out/shelf_bag
    convert_dataset --dataset shelf --root /path/to/shelf --frames 300:451 --output out/shelf
    convert_dataset --dataset campus_synthetic --frames 0:200 --seed 0 --output out/campus_syn
    convert_dataset --dataset detections --root /path/to/recording --output out/recording_bag

Datasets:
- `shelf`: a folder in the Shelf detection layout (`data.shelf`; default: the bundled copy),
  OpenPose BODY_25 detections rendered into part fields (`data.body25.to_part_fields`), frames
  numbered from 300 as in the Shelf dataset.
- `detections`: any recording in that layout (`--root DIR`, required; `data.detection_layout`:
  any cameras, frames and image size), frames numbered from 0, `--frame-rate` Hz (25).
- `campus_synthetic`: the three real Campus cameras (bundled `data/campus/calibration_campus.json`,
  360 x 288 images) watching synthetic people from motion capture
  (`data.synthetic.make_campus_scene`); clearly synthetic, for tests and demos only.

The bag layout (topics, stamps = frame / frame rate, metadata) is described in `data.bags`.
"""
import argparse
import sys
import time

from ..data import bags
from ..data.head_map import DEFAULT_HEAD_MAP, HEAD_MAPS
from ..data.paths import data_root


def parse_frames(text: str, frames):
    """Turn 'first:stop' (dataset frame numbers, stop exclusive) into (start index, count)."""
    if not text:
        return 0, None
    try:
        first, stop = (int(v) for v in text.split(':'))
    except ValueError as err:
        raise ValueError(f'--frames must be FIRST:STOP, got {text!r}') from err
    if first not in frames:
        raise ValueError(f'--frames: frame {first} not in the dataset ({frames[0]}..{frames[-1]})')
    start = list(frames).index(first)
    return start, max(0, stop - first)


def make_source(args):
    """Build the DatasetSource named by the arguments."""
    if args.dataset == 'shelf':
        root = args.root or data_root() / 'shelf'
        return bags.ShelfSource(root, stride=args.stride, sigma_px=args.sigma,
                                half_width_px=args.half_width, paf_power=args.paf_power,
                                head_map=args.head_map)
    if args.dataset == 'detections':
        from ..data.detection_layout import load_detection_recording
        if not args.root:
            raise ValueError('--dataset detections needs --root DIR (the recording folder)')
        recording = load_detection_recording(args.root, frame_rate=args.frame_rate,
                                             use_ground_truth=False)
        return bags.DetectionSource(recording, 'detections', stride=args.stride,
                                    sigma_px=args.sigma, half_width_px=args.half_width,
                                    paf_power=args.paf_power, head_map=args.head_map)
    if args.dataset == 'campus_synthetic':
        from ..data import synthetic
        scene = synthetic.make_campus_scene(args.people, args.num_frames, args.seed,
                                            calibration=args.root, stride=args.stride,
                                            sigma_px=args.sigma,
                                            paf_half_width_px=args.half_width)
        return bags.SyntheticSource(scene, name='campus_synthetic')
    raise ValueError(f'unknown dataset {args.dataset!r}')


def build_parser():
    """Return the command line parser."""
    parser = argparse.ArgumentParser(prog='convert_dataset', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--dataset', required=True,
                        choices=('shelf', 'detections', 'campus_synthetic'))
    parser.add_argument('--output', required=True, help='bag folder to write (rosbag2, MCAP)')
    parser.add_argument('--root', help='dataset folder (shelf, detections) or calibration json '
                        '(campus_synthetic)')
    parser.add_argument('--frame-rate', type=float, default=25.0,
                        help='detections: frames per second of the recording')
    parser.add_argument('--frames', default='', help='FIRST:STOP dataset frame numbers')
    parser.add_argument('--encoding', default='uint8', choices=sorted(bags.ENCODINGS))
    parser.add_argument('--stride', type=float, default=8.0, help='pixels per field cell')
    parser.add_argument('--sigma', type=float, default=7.0, help='Gaussian sigma, pixels')
    parser.add_argument('--half-width', type=float, default=None,
                        help='PAF band half width in pixels (default: the stride)')
    parser.add_argument('--head-map', choices=HEAD_MAPS, default=DEFAULT_HEAD_MAP,
                        help='how nose, eyes and ears make the nose map (data.head_map)')
    parser.add_argument('--paf-power', type=float, default=None,
                        help='raise Shelf affinity scores to this power (source used 0.2)')
    parser.add_argument('--people', type=int, default=3, help='campus_synthetic: people')
    parser.add_argument('--num-frames', type=int, default=200,
                        help='campus_synthetic: frames in the scene')
    parser.add_argument('--seed', type=int, default=0, help='campus_synthetic: scene seed')
    parser.add_argument('--no-compress', action='store_true', help='no zstd chunk compression')
    parser.add_argument('--overwrite', action='store_true')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    return parser


class _Progress:
    """A tqdm bar over the frames written (on stderr; hidden when it is not a terminal)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar = None

    def __call__(self, done: int, total: int):
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit='frame', desc='convert_dataset', file=sys.stderr,
                            disable=None, mininterval=0.5)
        self.bar.update(done - self.bar.n)

    def close(self):
        """End the bar."""
        if self.bar is not None:
            self.bar.close()


def main(argv=None) -> int:
    """Entry point."""
    args = build_parser().parse_args(argv)
    began = time.perf_counter()
    progress = _Progress(not args.no_progress)
    try:
        source = make_source(args)
        start, count = parse_frames(args.frames, list(source.frames))
        stats = bags.write_bag(source, args.output, encoding=args.encoding,
                               compress=not args.no_compress, overwrite=args.overwrite,
                               start=start, count=count, progress=progress)
    except ValueError as err:
        progress.close()
        print(f'convert_dataset: error: {err}', file=sys.stderr)
        return 2
    progress.close()
    print(f'wrote {stats.path}: {stats.frames} frames, {stats.messages} messages, '
          f'{stats.size_bytes / 1e6:.1f} MB in {time.perf_counter() - began:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())

# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""One onnxruntime session for a 2D front end: threads, CUDA when asked and present."""
from pathlib import Path

SPINNING_KEY = 'session.intra_op.allow_spinning'


def open_session(model_path: Path, device: str, num_threads: int, what: str):
    """Return an onnxruntime.InferenceSession of model_path; ValueError naming `what`.

    num_threads > 0 caps the intra-op threads (0: onnxruntime's default; idle ones do not spin);
    a 'cuda[:N]' device uses the CUDA provider when this onnxruntime build has it, the CPU
    otherwise.
    """
    import onnxruntime as ort
    if not Path(model_path).is_file():
        raise FileNotFoundError(f'{what} {model_path} does not exist')
    options = ort.SessionOptions()
    if num_threads > 0:
        options.intra_op_num_threads = int(num_threads)
    # Idle pool threads sleep instead of spinning: the front end shares its cores with the
    # tracker (and, on a robot, everything else); spinning cost 15% more CPU and 30% more wall
    # time per 5-camera MoveNet frame at 2 threads on the loaded 2-core machine.
    options.add_session_config_entry(SPINNING_KEY, '0')
    providers = ['CPUExecutionProvider']
    if str(device).startswith('cuda') and 'CUDAExecutionProvider' in ort.get_available_providers():
        index = str(device).partition(':')[2] or '0'
        providers.insert(0, ('CUDAExecutionProvider', {'device_id': int(index)}))
    try:
        return ort.InferenceSession(str(model_path), options, providers=providers)
    except Exception as err:  # noqa: B902 - onnxruntime raises its own error types
        raise ValueError(f'cannot load {what} {model_path}: {err}') from err

# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Start and stop a node like a well-behaved command: one clear line and exit 1, or exit 0.

Start-up failures (a missing, unreadable, empty or malformed parameter file, an unknown ROS
argument, an unknown or invalid parameter) end in one ``cannot start: ...`` line and exit code 1
instead of an rclpy traceback. SIGINT and SIGTERM at any moment (while importing torch, loading
models, or in the middle of a frame) end the process with exit code 0 and no traceback, after
destroying the node and shutting rclpy down, so that Fast DDS removes its shared-memory files.

rclpy's own signal handlers are not used: on SIGTERM they invalidate the context while a
callback may still be publishing ("publisher's context is invalid"). Instead a Python handler
raises ShutdownRequested wherever the main thread is, and the executor spins in short steps so
the handler runs promptly.
"""
import difflib
from pathlib import Path
import signal
import sys
from typing import Iterable, List, Optional, Sequence

# Parameters that rclpy declares itself or that ROS tools may set on any node.
ROS_OWN_PARAMETERS = ('use_sim_time', 'start_type_description_service')
ROS_OWN_PREFIXES = ('qos_overrides.',)
SPIN_STEP_S = 0.1  # longest delay between a signal and the node noticing it


class StartupError(RuntimeError):
    """The node cannot start with its parameters; the message says why."""


class ShutdownRequested(BaseException):
    """SIGINT or SIGTERM arrived; unwinds like KeyboardInterrupt, past `except Exception`."""


_signalled = []  # the signals received; once there is one, any unwinding is the shutdown


def shutdown_requested() -> bool:
    """Tell whether SIGINT or SIGTERM arrived."""
    return bool(_signalled)


def _request_shutdown(signum, frame):
    _signalled.append(signum)
    # Later signals during the clean-up must not interrupt it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise ShutdownRequested(signal.Signals(signum).name)


def install_shutdown_signals():
    """Make SIGINT and SIGTERM raise ShutdownRequested in the main thread."""
    signal.signal(signal.SIGINT, _request_shutdown)
    signal.signal(signal.SIGTERM, _request_shutdown)


def parameter_files(args: Sequence[str]) -> List[str]:
    """Return the --params-file arguments inside the --ros-args sections of a command line."""
    files, in_ros, expect_file = [], False, False
    for arg in args:
        if expect_file:
            files.append(arg)
            expect_file = False
        elif arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg == '--params-file':
            expect_file = True
    return files


def check_parameter_files(args: Sequence[str]):
    """Raise StartupError for a missing, unreadable, malformed or empty parameter file.

    rcl would report the first two with a C traceback-like message and take an empty file
    silently (the node then starts on defaults, which is never what was meant).
    """
    import yaml
    for name in parameter_files(args):
        path = Path(name)
        try:
            text = path.read_text()
        except OSError as err:
            raise StartupError(f'parameter file {name}: {err.strerror or err}') from None
        try:
            content = yaml.safe_load(text)
        except yaml.YAMLError as err:
            mark = getattr(err, 'problem_mark', None)
            where = f' line {mark.line + 1}' if mark is not None else ''
            problem = getattr(err, 'problem', None) or str(err).splitlines()[0]
            raise StartupError(f'parameter file {name}:{where}: {problem}') from None
        if not content:
            raise StartupError(f'parameter file {name} is empty')
        if not isinstance(content, dict) or not any(
                isinstance(v, dict) and 'ros__parameters' in v for v in content.values()):
            raise StartupError(f'parameter file {name} has no "<node name>: ros__parameters:" '
                               'section (e.g. "/**:" for any node)')


def unknown_parameters(given: Iterable[str], declared: Iterable[str]) -> List[str]:
    """Messages for each given name that is not declared, with the closest declared names."""
    declared = sorted(set(declared) | set(ROS_OWN_PARAMETERS))
    messages = []
    for name in sorted(set(given) - set(declared)):
        if name.startswith(ROS_OWN_PREFIXES):
            continue
        close = difflib.get_close_matches(name, declared, n=3, cutoff=0.6)
        hint = f' (did you mean {" or ".join(close)}?)' if close else ''
        messages.append(f'unknown parameter {name!r}{hint}')
    return messages


def reject_unknown_overrides(node, declared: Iterable[str]):
    """Raise StartupError naming every override (-p or parameter file) the node did not declare.

    rclpy keeps the overrides of the command line and parameter files for the node in
    _parameter_overrides and silently ignores those that are never declared.
    """
    messages = unknown_parameters(getattr(node, '_parameter_overrides', {}), declared)
    if messages:
        raise StartupError('; '.join(messages))


def _one_line(err: BaseException) -> str:
    """Return rcl's error text without its source locations (', at /project/src/...')."""
    text = ' '.join(str(err).split())
    return text.split(', at /')[0]


def _init_error(err: Exception) -> str:
    if type(err).__name__ == 'UnknownROSArgsError':
        return f'unknown ROS argument(s) {_one_line(err)} (see --ros-args --help)'
    return _one_line(err).replace('failed to initialize rcl: ', '')


def spin_node(node_factory, node_name: str, args: Optional[Sequence[str]] = None) -> int:
    """Create a node and spin it until SIGINT or SIGTERM; 0 then, 1 on a start-up error."""
    install_shutdown_signals()
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.logging import get_logger
    from rclpy.signals import SignalHandlerOptions
    node = executor = None
    code = 0
    try:
        check_parameter_files(sys.argv if args is None else args)
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as err:  # noqa: B902 - rcl's parse errors are RuntimeErrors
            raise StartupError(_init_error(err)) from None
        node = node_factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_STEP_S)
    except (ShutdownRequested, KeyboardInterrupt, ExternalShutdownException):
        pass
    except StartupError as err:
        get_logger(node_name).fatal(f'cannot start: {err}')
        code = 1
    except Exception:  # noqa: B902 - what a signal broke mid-call (e.g. an rcl call) is no bug
        if not shutdown_requested():
            raise
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def run_node_module(module_name: str) -> int:
    """Console-script entry: quiet signals first, then import the node module and run it.

    Importing the tracker takes seconds (torch): a signal then must not print a traceback.
    """
    install_shutdown_signals()
    try:
        import importlib
        module = importlib.import_module(module_name)
        return module.main()
    except BaseException:  # noqa: B902
        # A signal inside a C extension's initialisation surfaces as an ImportError.
        if shutdown_requested():
            return 0
        raise


def tracker_main() -> int:
    """Entry point of the `tracker` executable."""
    return run_node_module('mvbayes_ros.ros.tracker_node')


def part_fields_main() -> int:
    """Entry point of the `part_fields` executable."""
    return run_node_module('mvbayes_ros.ros.part_fields_node')

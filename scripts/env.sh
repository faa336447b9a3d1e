# Source this file (do not run it): `source scripts/env.sh`
#
# Sets up the shell for the pip-installed ROS 2 Jazzy of this repository: activates .venv,
# makes the venv prefix an ament prefix (the ROS wheels install share/ and lib/ there) and
# overlays the colcon workspace in install/. Run `bash scripts/setup.sh` once before.

_mvbayes_env_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The venv and colcon scripts reference unset variables: relax nounset/errexit while sourcing
# them and restore the caller's options afterwards.
_mvbayes_env_saved_opts="$(set +o)"
set +eu

if [ ! -x "$_mvbayes_env_root/.venv/bin/python" ]; then
    echo "scripts/env.sh: $_mvbayes_env_root/.venv is missing; run: bash scripts/setup.sh" >&2
else
    # shellcheck disable=SC1091
    source "$_mvbayes_env_root/.venv/bin/activate"
    case ":${AMENT_PREFIX_PATH:-}:" in
        *":$VIRTUAL_ENV:"*) ;;
        *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
    esac
    if [ -f "$_mvbayes_env_root/install/setup.bash" ]; then
        # shellcheck disable=SC1091
        source "$_mvbayes_env_root/install/setup.bash"
        # `ros2 run` does not exist here: put the package executables on PATH instead.
        # Appended, so that names like `record` never shadow the system's commands.
        _mvbayes_env_bin="$_mvbayes_env_root/install/mvbayes_ros/lib/mvbayes_ros"
        case ":$PATH:" in
            *":$_mvbayes_env_bin:"*) ;;
            *) export PATH="$PATH:$_mvbayes_env_bin" ;;
        esac
        unset _mvbayes_env_bin
    else
        echo "scripts/env.sh: no colcon workspace in install/; run: bash scripts/setup.sh" >&2
    fi
fi

eval "$_mvbayes_env_saved_opts"
unset _mvbayes_env_root _mvbayes_env_saved_opts

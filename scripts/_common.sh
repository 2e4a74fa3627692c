# shellcheck shell=bash
# Shared helpers for the scripts in this folder. Source it, do not execute it:
#
#   ensure_venv            create or update the venv of $MONOWHEEL_DISTRO, put it first on PATH
#   ros_env                export a loopback-only ROS 2 environment on a private domain id
#   in_private_netns CMD   run CMD in a network namespace of its own (loopback only)
#
# Settings (environment):
#   MONOWHEEL_DISTRO         ROS 2 distribution of the venv: kilted (default) or jazzy; its
#                            pins are requirements/<distro>.txt
#   MONOWHEEL_VENV           venv folder (default: <repo>/.venv for kilted, <repo>/.venv-<distro>
#                            for any other distribution)
#   MONOWHEEL_ROS_DOMAIN_ID  ROS_DOMAIN_ID to use instead of one derived from the PID
#   CI=true                  in_private_netns fails instead of degrading to LOCALHOST only
#
# Errors exit the shell (the scripts run under `set -e`), so in an interactive shell run
# these in a subshell: ( source scripts/_common.sh; ensure_venv ).

if [[ "${BASH_SOURCE[0]}" == "$0" ]]; then
    echo "${BASH_SOURCE[0]}: source this file, do not execute it" >&2
    exit 2
fi

MW_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
MW_DISTROS=(kilted jazzy)  # every distribution CI tests (.ci/run), the default first
MW_DISTRO="${MONOWHEEL_DISTRO:-kilted}"
case " ${MW_DISTROS[*]} " in
    *" $MW_DISTRO "*) ;;
    *)
        printf '%s: MONOWHEEL_DISTRO=%s: must be one of: %s\n' "${0##*/}" "$MW_DISTRO" \
            "${MW_DISTROS[*]}" >&2
        exit 2
        ;;
esac
if [[ "$MW_DISTRO" == kilted ]]; then
    MW_VENV="${MONOWHEEL_VENV:-$MW_ROOT/.venv}"
else
    MW_VENV="${MONOWHEEL_VENV:-$MW_ROOT/.venv-$MW_DISTRO}"
fi
MW_REQUIREMENTS="$MW_ROOT/requirements/$MW_DISTRO.txt"
MW_STAMP="$MW_VENV/.monowheel-stamp"

mw_log() { printf '[%s] %s\n' "${0##*/}" "$*" >&2; }
mw_die() {
    mw_log "error: $*"
    exit 1
}

# Print the path of a Python 3.11 interpreter (the ROS 2 Kilted and Jazzy wheels are cp311 only).
mw_find_python() {
    local candidate
    for candidate in python3.11 python3; do
        if command -v "$candidate" >/dev/null 2>&1 \
            && "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null
        then
            "$candidate" -c 'import sys; print(sys.executable)'
            return 0
        fi
    done
    mw_die "Python 3.11 is needed (the ROS 2 wheels are built for CPython 3.11):" \
        "neither python3.11 nor a python3 of version 3.11 is on PATH"
}

# What the venv was built from, one 'key=sha256' per line. Changing requirements/<distro>.txt
# rebuilds the venv from scratch (so it holds exactly the pins); changing the packaging files
# only reinstalls the package (new entry points, data files).
_mw_want_stamp() {
    local req pkg
    req="$(sha256sum <"$MW_REQUIREMENTS")"
    pkg="$(cd "$MW_ROOT" && cat setup.py setup.cfg package.xml | sha256sum)"
    printf 'requirements=%s\npackage=%s\n' "${req%% *}" "${pkg%% *}"
}

_mw_activate() {
    export VIRTUAL_ENV="$MW_VENV" MONOWHEEL_DISTRO="$MW_DISTRO"
    case ":$PATH:" in
        *":$MW_VENV/bin:"*) ;;
        *) export PATH="$MW_VENV/bin:$PATH" ;;
    esac
    # The venv prefix is the ament prefix of the ROS wheels and of this package, so that
    # ament_index_python (get_package_share_directory) works as in a sourced ROS install.
    case ":${AMENT_PREFIX_PATH:-}:" in
        *":$MW_VENV:"*) ;;
        *) export AMENT_PREFIX_PATH="$MW_VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
    esac
    unset PYTHONHOME
    # ros_wheels_bootstrapper (a .pth in the venv) re-executes Python once with the venv's
    # ROS libraries on LD_LIBRARY_PATH, unless this guard says it already did; a guard
    # inherited from another venv's process would skip that, so it is dropped here.
    unset _ROS_WHEELS_BOOTSTRAP_COMPLETE
}

# The layout of a colcon install, in the venv prefix (scripts/_ament_layout.py says what and why):
# every console script also in lib/monowheel_sim/ (where `ros2 run` and launch_ros look), and
# setup.py's data_files (the ament index marker, package.xml, config/, launch/, urdf/, rviz/)
# linked one file at a time into share/, as `colcon build --symlink-install` does (the editable
# install (PEP 660) leaves data_files out; edits in the repo take effect without a reinstall).
# Quick and idempotent, so ensure_venv runs it every time: files added to data_files get linked.
_mw_ament_layout() {
    # -I -S: no site-packages (nor the ROS wheels' re-exec at start-up): quicker, stdlib only.
    "$MW_VENV/bin/python" -I -S "$MW_ROOT/scripts/_ament_layout.py" "$MW_VENV" \
        || mw_die "could not give $MW_VENV the ament layout (the line above says why)"
}

ensure_venv() {
    local want have="" lock_fd=""
    want="$(_mw_want_stamp)"
    [[ -f "$MW_STAMP" ]] && have="$(<"$MW_STAMP")"
    if [[ -x "$MW_VENV/bin/python" && "$have" == "$want" ]]; then
        _mw_ament_layout  # fast path: nothing to install, the layout follows the data files
        _mw_activate
        return 0
    fi

    # Serialise concurrent bootstraps (e.g. scripts/test and scripts/demo started together).
    # This file always exists and a shared read-only descriptor is enough for flock.
    if command -v flock >/dev/null 2>&1; then
        exec {lock_fd}<"${BASH_SOURCE[0]}"
        flock "$lock_fd"
        have=""
        [[ -f "$MW_STAMP" ]] && have="$(<"$MW_STAMP")"  # another process may have done it
    fi

    local start=$SECONDS python
    if [[ ! -x "$MW_VENV/bin/python" ]] \
        || [[ "$(sed -n 1p <<<"$have")" != "$(sed -n 1p <<<"$want")" ]]; then
        if [[ -e "$MW_VENV" && ! -f "$MW_VENV/pyvenv.cfg" ]] \
            && [[ -n "$(ls -A "$MW_VENV" 2>/dev/null)" ]]; then
            mw_die "$MW_VENV exists and is not a venv; refusing to clear it"
        fi
        python="$(mw_find_python)"
        mw_log "creating $MW_VENV with $python and installing requirements/$MW_DISTRO.txt ..."
        rm -f "$MW_STAMP"
        "$python" -m venv --clear "$MW_VENV"
        "$MW_VENV/bin/python" -m pip install --require-virtualenv --disable-pip-version-check \
            --quiet --progress-bar off -r "$MW_REQUIREMENTS"
        local check
        check="$("$MW_VENV/bin/python" -m pip check 2>&1)" \
            || mw_die "pip check found inconsistent requirements in $MW_VENV: $check"
        have=""
    fi
    if [[ "$have" != "$want" ]]; then
        mw_log "installing monowheel_sim (editable) into $MW_VENV ..."
        # Editable, so that edits under monowheel_sim/ need no reinstall. Where the console
        # scripts land (checked with setuptools 68.1.2, pip 23.2.1): a PEP 660 editable
        # install (pip -e with setuptools >= 64, also with editable_mode=compat) and a plain
        # `pip install .` both leave writing them to pip, which puts them in $MW_VENV/bin from
        # the wheel's entry points and ignores setup.cfg's script dirs. Only the legacy
        # `setup.py develop` (which pip falls back to with setuptools < 64) honours
        # [develop] script_dir and hides them in $MW_VENV/lib/monowheel_sim, off PATH.
        # Hence --no-build-isolation: the build uses the setuptools/wheel pinned in
        # requirements/<distro>.txt (>= 64, reproducible, nothing fetched). setup.cfg's dirs stay
        # as they are for colcon; _mw_ament_layout below checks that the scripts are in
        # $MW_VENV/bin and links them into $MW_VENV/lib/monowheel_sim for ros2 run and launch.
        "$MW_VENV/bin/python" -m pip install --require-virtualenv --disable-pip-version-check \
            --quiet --progress-bar off --no-build-isolation --no-deps --editable "$MW_ROOT"
    fi
    _mw_ament_layout  # also checks that every console script is in $MW_VENV/bin
    printf '%s\n' "$want" >"$MW_STAMP.tmp"
    mv "$MW_STAMP.tmp" "$MW_STAMP"
    mw_log "venv ready in $((SECONDS - start)) s"
    [[ -n "$lock_fd" ]] && exec {lock_fd}<&-
    _mw_activate
}

# A ROS 2 environment that cannot reach other hosts, nor be reached by them: Fast DDS bound to
# loopback (config/fastdds_localhost.xml) and a domain id of its own. The rules are those of
# monowheel_sim/ros_environment.py (docs/security.md), with inherited settings that would reach
# further replaced (a note names each) rather than refused: the scripts' runs never leave the
# machine, whatever the calling shell holds. Fast DDS accepts domain ids 0..232; on Linux only
# 0..101 keep its ports (7400 + 250 * id + ...) below the kernel's ephemeral range, so the
# default is 1..101.
ros_env() {
    local id="${MONOWHEEL_ROS_DOMAIN_ID:-$(($$ % 101 + 1))}"
    if ! [[ "$id" =~ ^[0-9]+$ ]] || ((10#$id > 232)); then
        mw_die "MONOWHEEL_ROS_DOMAIN_ID='$id': must be an integer in 0..232 (0..101 on Linux)"
    fi
    if ((10#$id > 101)); then
        mw_log "warning: ROS_DOMAIN_ID=$id > 101 may clash with ephemeral ports on Linux"
    fi
    export ROS_DOMAIN_ID="$((10#$id))"
    local commands
    commands="$("$MW_VENV/bin/python" -m monowheel_sim.ros_environment --replace \
        --tag "${0##*/}")" || mw_die "could not set up the loopback-only ROS 2 environment"
    eval "$commands"
    if [[ -z "${RCUTILS_COLORIZED_OUTPUT:-}" ]]; then
        if [[ -t 2 ]]; then
            export RCUTILS_COLORIZED_OUTPUT=1
        else
            export RCUTILS_COLORIZED_OUTPUT=0
        fi
    fi
    export PYTHONUNBUFFERED=1
}

# Runs inside the new namespace (its text is handed to `bash -c`): bring loopback up, check
# it is (ioctl/netlink see the new namespace; /sys/class/net would still show the old one).
_mw_netns_exec() {
    if command -v ip >/dev/null 2>&1; then
        ip link set lo up && ip -o link show lo | grep -q '[<,]UP[,>]'
    else
        python3 -c '
import fcntl, socket, struct, sys
SIOCGIFFLAGS, SIOCSIFFLAGS, IFF_UP = 0x8913, 0x8914, 0x1
def flags(s):
    return struct.unpack("16sh", fcntl.ioctl(s, SIOCGIFFLAGS, struct.pack("16sh", b"lo", 0)))[1]
with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
    fcntl.ioctl(s, SIOCSIFFLAGS, struct.pack("16sh", b"lo", flags(s) | IFF_UP))
    sys.exit(0 if flags(s) & IFF_UP else 1)
'
    fi || {
        echo "in_private_netns: could not bring up loopback in the new namespace" >&2
        exit 1
    }
    exec "$@"
}

# Run "$@" in a network namespace of its own holding only loopback, keeping the environment
# (PATH with the venv, ROS_* ...). Root can use `unshare -n`; others need a user namespace
# too (`unshare -rn`, which maps the user to root inside so that it may bring loopback up).
in_private_netns() {
    local -a unshare_cmd=()
    if unshare -n true 2>/dev/null; then
        unshare_cmd=(unshare -n)
    elif unshare -rn true 2>/dev/null; then
        unshare_cmd=(unshare -rn)
    fi
    if ((${#unshare_cmd[@]} == 0)); then
        if [[ "${CI:-}" == true ]]; then
            mw_die "cannot create a private network namespace (both 'unshare -n' and" \
                "'unshare -rn' failed); under CI=true tests must not run without one"
        fi
        mw_log "warning: no private network namespace ('unshare -n' and 'unshare -rn' failed);" \
            "running with ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-unset}"
        "$@"
        return
    fi
    "${unshare_cmd[@]}" -- bash -c "$(declare -f _mw_netns_exec); _mw_netns_exec \"\$@\"" \
        in_private_netns "$@"
}

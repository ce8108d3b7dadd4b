#!/usr/bin/env bash
# Install Debian's pure-Python ROS 1 packages and let ONE virtualenv import only them.
#
# Usage (as root, from the repo root): .ci/install_ros.sh [PYTHON]   (default .venv/bin/python)
#
# 1. apt-get installs python3-rospy, python3-rosmaster, python3-genpy and python3-geometry-msgs
#    (with their 15 pure-Python dependencies; /usr/bin/rosmaster comes with python3-rosmaster).
# 2. Builds <venv>/ros-dist-packages: symlinks to the top-level modules of exactly those Debian
#    packages, skipping every module the venv can already import (its numpy, pyparsing,
#    dateutil, ... win), and appends that directory to the venv's sys.path with a .pth file.
#    A .pth directory comes after site-packages, so nothing from Debian can shadow the venv.
# Idempotent: rerunning rebuilds the directory. Remove with: rm -r <venv>/ros-dist-packages
# <site-packages>/relopush-ros.pth
set -euo pipefail
PY=${1:-.venv/bin/python}
DIST=/usr/lib/python3/dist-packages
ROS_DEBS="python3-rospy python3-rosmaster python3-genpy python3-geometry-msgs"
# The install closure of ROS_DEBS on bookworm, plus python3-yaml (rospy needs yaml).
CLOSURE="$ROS_DEBS python3-catkin python3-catkin-pkg python3-dateutil python3-roman
 python3-docutils python3-defusedxml python3-empy python3-genmsg python3-std-msgs
 python3-roscpp-msg python3-rospkg python3-rosgraph python3-rosgraph-msgs python3-roslib
 python3-yaml python3-pyparsing"

if ! dpkg -s $ROS_DEBS >/dev/null 2>&1; then
    if [ "$(id -u)" != 0 ]; then
        echo "install_ros.sh: run as root to apt-get install $ROS_DEBS" >&2
        exit 1
    fi
    apt-get update -q
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $ROS_DEBS
fi

site=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
prefix=$("$PY" -c 'import sys; print(sys.prefix)')
target="$prefix/ros-dist-packages"
pth="$site/relopush-ros.pth"
rm -f "$pth"
rm -rf "$target"
mkdir -p "$target"

# Top-level entries of the closure's packages in Debian's dist-packages.
entries=$(for deb in $CLOSURE; do dpkg -L "$deb" 2>/dev/null || true; done \
    | grep -E "^$DIST/[^/]+$" | sort -u)
for path in $entries; do
    name=$(basename "$path")
    case "$name" in
        *.egg-info|*.dist-info|__pycache__) continue ;;
    esac
    module=${name%.py}
    if "$PY" -c "import importlib.util, sys; sys.exit(importlib.util.find_spec('$module') is not None)" \
        2>/dev/null; then
        ln -s "$path" "$target/$name"
    fi
done
echo "$target" > "$pth"
# Debian's yaml has a compiled part for CPython 3.11; any other venv Python gets pip's.
if ! "$PY" -c "import yaml" 2>/dev/null; then
    rm -f "$target/yaml" "$target/_yaml"
    "$PY" -m pip install -q "pyyaml>=6"
fi
echo "install_ros.sh: $pth -> $target ($(ls "$target" | tr '\n' ' '))"
"$PY" - <<'PY'
import genpy, rosgraph, rosmaster, rospy, yaml
from geometry_msgs.msg import PoseStamped
print("install_ros.sh: rospy", rospy.__file__, "yaml C loader", hasattr(yaml, "CSafeLoader"))
PY

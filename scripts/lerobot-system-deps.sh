#!/usr/bin/env bash
# Installs the shared FFmpeg libraries torchcodec (LeRobot's video decoder, in .venv-lerobot)
# loads, only where they are missing. Debian 12 / Ubuntu with FFmpeg 5 or 6; needs root or sudo.
set -euo pipefail
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
if have_lib 'libavcodec.so.5[89]\|libavcodec.so.60\|libavcodec.so.61'; then
  exit 0
fi
pkgs=(libavutil57 libavcodec59 libavformat59 libavdevice59 libavfilter8 libswscale6 libswresample4)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "trajgen: need root to install: ${pkgs[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
$SUDO apt-get update -qq || true
echo "trajgen: installing FFmpeg's shared libraries for torchcodec: ${pkgs[*]}"
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${pkgs[@]}"

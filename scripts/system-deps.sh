#!/usr/bin/env bash
# Installs the system libraries trajgen needs (headless EGL rendering through
# Mesa, ffmpeg is shipped by imageio-ffmpeg, libseccomp for the sandbox),
# only where they are missing. Debian/Ubuntu; needs root or sudo.
# Optional, for tests only: Chromium (headless; the HTML report), Xvfb and xwd (the live
# viewer). They are installed when missing if they can be; when not, those tests skip.
set -euo pipefail

need=()
# ldconfig is in /sbin, which a user's PATH (or a bare environment's) often leaves out
LDCONFIG=$(command -v ldconfig || command -v /sbin/ldconfig || command -v /usr/sbin/ldconfig || echo ldconfig)
have_lib() { "$LDCONFIG" -p 2>/dev/null | grep -q "$1"; }
have_lib 'libEGL.so.1' || need+=(libegl1)
have_lib 'libEGL_mesa.so.0' || need+=(libegl-mesa0)
have_lib 'libOpenGL.so.0' || need+=(libopengl0)
[ -e /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so ] || [ -e /usr/lib/aarch64-linux-gnu/dri/swrast_dri.so ] \
  || ls /usr/lib/*/dri/*swrast* >/dev/null 2>&1 || need+=(libgl1-mesa-dri)
have_lib 'libseccomp.so.2' || need+=(libseccomp2)

optional=()
command -v chromium >/dev/null || command -v chromium-browser >/dev/null || optional+=(chromium)
# the live viewer's test: a virtual display and a screenshot tool
command -v Xvfb >/dev/null || optional+=(xvfb)
command -v xwd >/dev/null || optional+=(x11-apps)

if [ ${#need[@]} -eq 0 ] && [ ${#optional[@]} -eq 0 ]; then
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null && { [ ${#need[@]} -gt 0 ] || sudo -n true 2>/dev/null; }; then
    SUDO="sudo"
  elif [ ${#need[@]} -gt 0 ]; then
    echo "trajgen: need root to install: ${need[*]} (apt-get install ${need[*]})" >&2; exit 1
  else
    echo "trajgen: optional ${optional[*]} not installed (no root); the tests that need them will skip" >&2
    exit 0
  fi
fi
$SUDO apt-get update -qq || true
if [ ${#need[@]} -gt 0 ]; then
  echo "trajgen: installing system packages: ${need[*]}"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}"
fi
if [ ${#optional[@]} -gt 0 ]; then
  echo "trajgen: installing optional test packages: ${optional[*]}"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${optional[@]}" \
    || echo "trajgen: could not install ${optional[*]}; the HTML report test will skip" >&2
fi

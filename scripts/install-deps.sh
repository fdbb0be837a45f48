#!/usr/bin/env bash
# Installs the Debian 12 packages the engine needs (as root, or through sudo).
# Already-installed packages are left alone, so this is quick on a ready machine.
# python3 runs the layering check, numpy/scipy the Python peer of the bench,
# coinor-libipopt-dev the optional IPOPT bench target (found through pkgconf's
# pkg-config); chromium renders
# report.html in a test; liburdfdom-dev reads URDF robot models; mkdocs builds
# the user guide (docs/), which a test builds to find broken links; libopencv-dev
# is the hand-eye peer of the pixel kind's test (cv::calibrateHandEye).
set -euo pipefail
packages=(build-essential cmake libceres-dev libeigen3-dev libsuitesparse-dev libgflags-dev
          libgoogle-glog-dev nlohmann-json3-dev libgtest-dev libbenchmark-dev python3
          python3-numpy python3-scipy coinor-libipopt-dev pkgconf chromium libnanoflann-dev liburdfdom-dev
          mkdocs libopencv-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

#!/usr/bin/env bash
# Builds `shot_reference`, a command-line wrapper around PCL's SHOTEstimationOMP (SHOT352), the
# reference that nao_fusion.vision.shot.shot352 is checked against. Debian 12 (PCL 1.13), as root.
#   usage: tools/pcl_shot_reference/build.sh [OUT_DIR]   (default: tools/pcl_shot_reference/build,
#          git-ignored). Tests and benchmarks find OUT_DIR/shot_reference there or via the
#          environment variable NAO_FUSION_PCL_SHOT=/path/to/shot_reference.
#   then:  shot_reference IN.xyz OUT.csv SHOT_RADIUS [NORMAL_RADIUS] [--keypoints KP.xyz]
#                         [--lrf-radius R] [--threads T]      (format: see shot_reference.cpp)
# Footprint: about 250 MB of Debian packages (runtime PCL libraries, Eigen, Boost headers, g++);
# the PCL headers are unpacked from libpcl-dev into OUT_DIR/root (the full libpcl-dev would pull
# in ~1.5 GB of VTK/Qt).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-$here/build}
mkdir -p "$out"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends libpcl-features1.13 libpcl-common1.13 \
  libpcl-kdtree1.13 libpcl-search1.13 libpcl-octree1.13 libeigen3-dev libboost-dev g++ >/dev/null
if [ ! -d "$out/root/usr/include/pcl-1.13" ]; then
  tmp=$(mktemp -d)
  (cd "$tmp" && apt-get download libpcl-dev libflann-dev >/dev/null)
  for deb in "$tmp"/*.deb; do dpkg -x "$deb" "$out/root"; done
  rm -rf "$tmp"
fi
L=/usr/lib/x86_64-linux-gnu
g++ -std=c++17 -O2 -fopenmp -I"$out/root/usr/include/pcl-1.13" -I"$out/root/usr/include" \
  -I/usr/include/eigen3 "$here/shot_reference.cpp" -o "$out/shot_reference" \
  $L/libpcl_features.so.1.13 $L/libpcl_search.so.1.13 $L/libpcl_kdtree.so.1.13 $L/libpcl_common.so.1.13
echo "built $out/shot_reference"

#!/usr/bin/env bash
# The GPU package bundle, trimmed to what training needs there, in parts that fit one device call each beside the
# slim tree of tools/gpu/slim_tree.sh:
#   bash tools/gpu/slim_bundle.sh [PART_BYTES]     -> .gpu/s1 .. .gpu/sN (each: its part and `keep`)
# Built like ../shared/gpu/make-bundle (same package list, Python 3.12 wheels), then trimmed of what a headless
# training run on the GPU never loads (sizes uncompressed): warp-clang.so (67 MB, Warp's CPU-kernel compiler; Warp
# loads it only if present), mujoco/studio (28 MB, the viewer app), PyOpenGL and glfw (18 MB, windowed/EGL
# rendering: videos are rendered on the CPU), tensorboard and its server/markdown/werkzeug (the GPU image has its own).
# Split into parts by tools/gpu/split_bundle.sh --parts. On the GPU machine, back to back: call K carries .gpu/sK and runs `bash .gpu/sK/keep`; the call bringing the last
# part unpacks /tmp/gpusite (then `export PYTHONPATH=/tmp/gpusite:$PWD`).
set -euo pipefail
root=$(git rev-parse --show-toplevel)
cd "$root"
grep -qx '/.gpu/' .git/info/exclude 2>/dev/null || echo '/.gpu/' >> .git/info/exclude
part_bytes=${1:-52000000}
pkgs=$(grep -v '^#' ../shared/gpu/packages.txt | xargs)
work=.gpu/slim
if [[ ! -d $work/gpusite ]]; then
  rm -rf $work && mkdir -p $work/wheels
  plat="--platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 --platform manylinux_2_17_x86_64"
  plat="$plat --platform manylinux2014_x86_64 --platform manylinux1_x86_64"
  # shellcheck disable=SC2086
  python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp $plat \
    -d $work/wheels $pkgs
  # shellcheck disable=SC2086
  python3 -m pip install -q --no-deps --no-compile --target $work/gpusite --python-version 3.12 --implementation cp \
    --only-binary=:all: $plat $work/wheels/*.whl
  rm -rf $work/wheels
fi
site=$work/gpusite
rm -rf $site/warp/examples $site/warp/tests $site/bin $site/warp/bin/warp-clang.so $site/mujoco/studio \
  $site/OpenGL $site/glfw $site/tensorboard $site/tensorboard_data_server $site/markdown $site/werkzeug
tar -cf - -C $work gpusite | xz -T0 -9 > $work/bundle.tar.xz
bash tools/gpu/split_bundle.sh --parts s "$part_bytes" $work/bundle.tar.xz  # the parts and their `keep`
n=$(ls -d .gpu/s[0-9]* | wc -l)
ls -la .gpu/s*/
echo "bundle $(du -b $work/bundle.tar.xz | cut -f1) B in $n parts: carry .gpu/s1 .. .gpu/s$n, one per call"
